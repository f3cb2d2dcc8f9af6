"""End to end in the simulator: demonstrate, learn from images, reproduce with the arm, and check the
*ground-truth* end state. The default run covers each mode once; ``-m slow`` runs the 20-seed studies."""

import pytest

from sim.experiments.episode import EpisodeConfig, run_episode
from sim.taskfile import load_task


def episode(task, **kw):
    return run_episode(load_task(task), EpisodeConfig(**kw)).to_dict()


def test_symbolic_hanoi_plans_seven_legal_moves_and_succeeds():
    r = episode("tower-of-hanoi", mode="symbolic", seed=0)
    assert r["success"], r["score"]
    plans = r["reproduction"]["plans"]
    assert len(plans) == 1 and plans[0]["length"] == 7
    # ground truth: every step moved a disk onto something at least as large (bases are larger than disks)
    size = {"small": 0.06, "medium": 0.08, "large": 0.10, "base1": 1, "base2": 1, "base3": 1}
    for step in r["operations"]:
        truth = step["truth"]
        assert size[truth["moved"]] < size[truth["support"]], step
    assert all(rel["holds"] for rel in r["score"]["relations"])


def test_direct_replay_of_the_alphabet_from_a_random_start():
    r = episode("alphabet-ordering", mode="direct", seed=1)
    assert r["success"], r["score"]
    assert len(r["operations"]) == 4 and all(o["succeeded"] for o in r["operations"])
    assert max(o["truth"]["position_error_mm"] for o in r["operations"]) < 5.0


def test_intervention_is_noticed_and_the_robot_replans():
    r = episode("tower-of-hanoi", mode="symbolic", seed=2, variant="intervention")
    assert r["success"], r["score"]
    assert r["reproduction"]["replans"] >= 1
    # the tutor undid it: it failed on ground truth, and the robot saw that
    assert not r["operations"][0]["succeeded"] and not r["operations"][0]["believed"]
    assert all(o["succeeded"] and o["believed"] for o in r["operations"][1:])


def test_from_midway_the_plan_is_the_optimal_rest_and_from_the_goal_it_is_empty():
    mid = episode("tower-of-hanoi", mode="symbolic", seed=3, variant="midway")
    assert mid["success"] and mid["reproduction"]["plans"][0]["length"] == 4
    done = episode("tower-of-hanoi", mode="symbolic", seed=3, variant="solved")
    assert done["success"] and done["reproduction"]["plans"][0]["length"] == 0 and not done["operations"]


def test_camera_moved_between_demonstration_and_reproduction():
    r = episode("alphabet-ordering", mode="direct", seed=2, variant="camera-moved")
    assert r["success"], r["score"]


def test_direct_replay_builds_a_tower_whose_top_is_23_cm_up():
    """Five cubes on a pad: each top is matched in its own plane, 5 to 23 cm above the table."""
    r = episode("tall-tower", mode="direct", seed=0)
    assert r["success"], r["score"]
    ops = r["operations"]
    assert [o["truth"]["moved"] for o in ops] == ["red", "green", "blue", "yellow", "purple"]
    assert [o["truth"]["support"] for o in ops] == ["pad", "red", "green", "blue", "yellow"]
    assert max(o["truth"]["position_error_mm"] for o in ops) < 5.0
    assert ops[-1]["truth"]["pose"]["z"] > 0.2  # the top cube's centre, four cubes and the pad up
    assert all(rel["holds"] for rel in r["score"]["relations"])


@pytest.mark.slow
def test_planning_builds_the_tall_tower_and_perceives_every_level():
    r = episode("tall-tower", mode="symbolic", seed=0)
    assert r["success"], r["score"]
    assert all(o["succeeded"] and o["believed"] for o in r["operations"])
    assert len(r["operations"]) == 5


@pytest.mark.slow
@pytest.mark.parametrize("task", ["tower-of-hanoi", "alphabet-ordering", "roof-placement", "tall-tower"])
@pytest.mark.parametrize("mode", ["direct", "symbolic"])
def test_nineteen_of_twenty_seeds(task, mode):
    from sim.experiments.study import compare

    rows = compare(task, 20, modes=(mode,))["summary"]
    assert rows[0]["successes"] >= 19, rows


@pytest.mark.slow
def test_view_invariance_on_twenty_seeds():
    from sim.experiments.study import compare

    rows = compare("alphabet-ordering", 20, variants=("camera-moved",), modes=("direct",))["summary"]
    assert rows[0]["successes"] >= 19, rows



def test_a_user_edited_goal_is_executed(tmp_path):
    """Write the problem, change the goal to the third base, execute it through the problem file."""
    from symbolic.learn import build_model
    from sim.experiments.episode import demonstrate
    from vsl.learning.task import learn

    task = load_task("tower-of-hanoi")
    demo = demonstrate(task, EpisodeConfig(seed=0))
    model = build_model(learn(demo), name=task.name)  # as vsl run names the domain it writes
    # the base the demonstration left empty at the end is the third one
    bases = [i.name for i in model.instances if i.kind == "landmark"]
    target = next(b for b in bases if not any(a[2] == b for a in model.goal) and
                  not any(a[0] == "on" and a[2] == b for a in model.demo_states[0]))
    bottom = next(a for a in model.goal if a[2] in bases)
    goal = "\n".join(f"    ({' '.join(a if a != bottom else (a[0], a[1], target))})" for a in sorted(model.goal))
    edited = tmp_path / "edited.pddl"
    objects = " ".join(f"{i.name} - {i.type}" for i in model.instances)
    edited.write_text(f"(define (problem edited) (:domain {model.domain.name})\n"
                      f"  (:objects table - surface {objects})\n  (:init)\n  (:goal (and\n{goal})))\n")
    r = run_episode(task, EpisodeConfig(seed=0, mode="symbolic", problem_file=edited)).to_dict()
    assert r["success"]
    assert r["final_supports"]["large"] == "base3"
    assert r["final_supports"]["medium"] == "large" and r["final_supports"]["small"] == "medium"


def test_symbolic_roof_placement_puts_the_third_roof_below_a_free_body():
    r = episode("roof-placement", mode="symbolic", seed=0)
    assert r["success"], r["score"]
    actions = r["reproduction"]["plans"][0]["actions"]
    assert len(actions) == 3 and sum("put-at" in a for a in actions) == 3
    # ground truth: three different roofs moved, each ending next to a body
    assert len({s["truth"]["moved"] for s in r["operations"]}) == 3


def test_without_the_adaptive_frame_the_third_roof_goes_to_a_house_that_has_one():
    from vsl.perception.matching import MatchParams
    from vsl.settings import Settings

    on = episode("roof-placement", mode="direct", seed=9)
    off = episode("roof-placement", mode="direct", seed=9, settings=Settings(match=MatchParams(adaptive=False)))
    assert on["success"], on["score"]
    assert not off["success"]
    # the first two roofs land on houses either way; it is the third that needs the bigger frame
    assert all(o["succeeded"] for o in off["operations"][:2])


def test_planning_turns_each_stack_as_the_demonstration_showed_that_pair():
    """Two stacks of three, of sizes no other task has: a square plate's frame lies a quarter-turn
    off its pattern, so the block on it and the tile on the block are turned as their own pairs
    were shown, not as the first stack (brick on slab) was."""
    r = episode("two-stacks", mode="symbolic", seed=0)
    assert r["success"], r["score"]
    turned = {o["truth"]["moved"]: o["truth"]["yaw_error_deg"] for o in r["operations"] if "yaw_error_deg" in o["truth"]}
    assert all(o["succeeded"] for o in r["operations"]), [o.get("reason") for o in r["operations"]]
    assert max((abs(v) for v in turned.values()), default=0.0) < 5.0, turned
    assert all(rel["holds"] for rel in r["score"]["relations"])


@pytest.mark.slow
def test_a_tall_block_that_wedges_between_the_pads_is_let_go_again_not_carried_off():
    """Seed 9 without depth: the 50 mm block, held near its top, turns a few degrees as the pads
    back off and wedges across them; it is squeezed square and let go again, and stays on the plate."""
    r = episode("two-stacks", mode="direct", seed=9, variant="colour-only")
    block = next(o for o in r["operations"] if o["truth"]["moved"] == "block")
    assert block["truth"]["support"] == "plate" and block["truth"]["position_error_mm"] < 5.0, block["truth"]
    assert r["success"], r["score"]


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["direct", "symbolic"])
def test_without_depth_the_top_cube_of_the_tall_tower_is_not_taken_for_a_thick_one(mode):
    """Seed 13 without depth: nothing is put on the top cube, so only its outline could say how
    thick it is, and on the tower its region held a rim that fitted 78 mm (it is 45). The robot
    then reached 39 mm up for it and closed its fingers on nothing. Such a fit is no evidence now:
    it is taken to be like the cubes whose thickness the tower showed."""
    r = episode("tall-tower", mode=mode, seed=13, variant="colour-only")
    top = r["learned"]["operations"][-1]
    assert abs(top["thickness"] - 0.045) < 0.008, top
    assert r["success"], r["score"]


@pytest.mark.slow
def test_without_depth_a_twin_found_by_few_features_is_still_a_candidate():
    """Roof-placement seed 9 without depth: the free body was found by 6 features where the one that
    already had its roof was found by 21; it used to be dropped before the adaptive frame could
    compare them, and the roof went onto the taken body."""
    r = episode("roof-placement", mode="direct", seed=9, variant="colour-only")
    assert r["success"], r["score"]
