"""The Python API as the README shows it, and the executive driven by a world that is not the simulator."""

import math
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def hanoi_demo(tmp_path_factory):
    from sim.experiments.episode import EpisodeConfig, demonstrate
    from sim.taskfile import load_task
    from vsl.learning.demonstration import save_demonstration

    folder = tmp_path_factory.mktemp("api") / "hanoi-demo"
    save_demonstration(folder, demonstrate(load_task("tower-of-hanoi"), EpisodeConfig(seed=0)))
    return folder


def readme_example() -> str:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## Python API", 1)[1]
    return re.search(r"```python\n(.*?)```", section, re.S).group(1)


def run_python(code: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, capture_output=True, text=True, timeout=600)


def test_the_readme_example_runs_and_never_touches_the_simulator(hanoi_demo):
    code = readme_example() + textwrap.dedent("""
        import sys
        assert "pybullet" not in sys.modules and "sim" not in sys.modules, "the API reached the simulator"
        print("NO-SIMULATOR")
    """)
    r = run_python(code, hanoi_demo.parent)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "NO-SIMULATOR" in r.stdout
    assert (hanoi_demo.parent / "hanoi-pddl" / "domain.pddl").is_file()
    problem = (hanoi_demo.parent / "hanoi-pddl" / "problem.pddl").read_text()
    assert "(:goal" in problem and "(on blue-bar green-bar)" in problem
    # both modes replayed all seven demonstrated moves in the recorded world and believed them done
    assert "direct True" in r.stdout and "symbolic True" in r.stdout
    assert r.stdout.count("'(put-on ") == 7


def test_a_learned_task_saved_and_loaded_gives_the_same_model_and_the_same_poses(hanoi_demo, tmp_path):
    import vsl
    import symbolic
    from symbolic.pddl import domain_text, problem_text
    from vsl.io import read_depth_mm, read_rgb

    learned = vsl.learn_folder(hanoi_demo)
    learned.save(tmp_path / "learned")
    again = vsl.LearnedTask.load(tmp_path / "learned")
    assert len(again.operations) == len(learned.operations) == 7
    for a, b in zip(learned.operations, again.operations):
        assert np.allclose(a.pick.centre, b.pick.centre) and a.rotation == b.rotation
        assert np.array_equal(a.pre_observation.core.descriptors, b.pre_observation.core.descriptors)
        assert a.post_observation.view is not None and b.post_observation.exclude is not None
    rgb, depth = read_rgb(hanoi_demo / "op04_pre.png"), read_depth_mm(hanoi_demo / "op04_pre_depth.png")
    one = symbolic.pddl_for_image(symbolic.build_model(learned), rgb, depth)
    two = symbolic.pddl_for_image(symbolic.build_model(again), rgb, depth)
    assert one.domain == two.domain and one.problem == two.problem
    assert domain_text(symbolic.build_model(again).domain) == one.domain
    assert problem_text(two.problem_record) == two.problem


def test_a_damaged_learned_folder_is_one_clear_error(hanoi_demo, tmp_path):
    import vsl

    learned = vsl.learn_folder(hanoi_demo)
    learned.save(tmp_path / "learned")
    (tmp_path / "learned" / "arrays.npz").write_bytes(b"not an archive")
    with pytest.raises(vsl.VslError, match="arrays.npz"):
        vsl.LearnedTask.load(tmp_path / "learned")
    with pytest.raises(vsl.VslError, match="not a learned task"):
        vsl.LearnedTask.load(tmp_path)
    (tmp_path / "notes").mkdir()
    (tmp_path / "notes" / "mine.txt").write_text("keep me")
    with pytest.raises(vsl.VslError, match="not overwriting"):
        learned.save(tmp_path / "notes")
    assert (tmp_path / "notes" / "mine.txt").read_text() == "keep me"


class RecordedWorld:
    """Shows the demonstration's images in turn and logs what it is told; drops the k-th
    command's object (the arm reports a failed grasp) if asked."""

    def __init__(self, demo, fail_at: int = 0):
        self.images = [demo.operations[0].pre] + [op.post for op in demo.operations]
        self.commands, self.fail_at, self.shown = [], fail_at, 0

    def observe(self):
        return self.images[min(self.shown, len(self.images) - 1)]

    def execute(self, command):
        import vsl

        self.commands.append(command)
        if len(self.commands) == self.fail_at:
            return vsl.ExecutionReport(False, "the object slipped")
        self.shown += 1
        return vsl.ExecutionReport(True)


def test_direct_replay_in_a_recorded_world_commands_the_demonstrated_poses(hanoi_demo):
    import vsl

    demo = vsl.load_demonstration(hanoi_demo)
    learned = vsl.learn(demo)
    world = RecordedWorld(demo)
    run = vsl.reproduce(world, vsl.DirectReplay(learned), learned.calibrator())
    assert run.believed_done and len(run.steps) == 7 and all(s.believed for s in run.steps)
    for command, op in zip(world.commands, learned.operations):
        # the pick is where the object was seen in the demonstration, the place where it was put
        assert math.dist((command.pick.x, command.pick.y), op.pick.centre) < 0.003
        assert math.dist((command.place.x, command.place.y), op.place.centre) < 0.003
    assert run.to_dict()["steps"][0]["command"]["pick"]["x"] == pytest.approx(world.commands[0].pick.x)


def test_a_failed_grasp_stops_replay_and_makes_the_planner_replan(hanoi_demo):
    import vsl
    import symbolic

    demo = vsl.load_demonstration(hanoi_demo)
    learned = vsl.learn(demo)
    direct = vsl.reproduce(RecordedWorld(demo, fail_at=2), vsl.DirectReplay(learned), learned.calibrator())
    assert not direct.believed_done and len(direct.steps) == 2 and not direct.steps[1].believed
    assert "slipped" in direct.steps[1].reason
    world = RecordedWorld(demo, fail_at=2)
    planned = vsl.reproduce(world, symbolic.PlannedPolicy(symbolic.build_model(learned), planner="fast-downward"),
                            learned.calibrator())
    # the world did not change at the failed step: the robot sees that, replans from what it sees, and goes on
    assert planned.believed_done and planned.record["replans"] == 1
    assert len(planned.steps) == 8 and not planned.steps[1].believed and planned.steps[2].replanned


def test_a_learned_task_is_never_saved_over_a_demonstration(hanoi_demo, tmp_path):
    import shutil

    import vsl

    copy = tmp_path / "demo"
    shutil.copytree(hanoi_demo, copy)
    (copy / "learned.json").write_text('{"format": "vsl-learned/1"}')  # a saved model's manifest, left there
    learned = vsl.learn_folder(copy)
    with pytest.raises(vsl.VslError, match="demonstration folder"):
        learned.save(copy)
    assert (copy / "demo.json").is_file() and (copy / "op01_pre.png").is_file()


def test_a_policy_can_drive_a_second_run_and_a_missing_last_operation_is_not_done(hanoi_demo):
    import vsl
    import symbolic

    demo = vsl.load_demonstration(hanoi_demo)
    learned = vsl.learn(demo)
    for policy in (vsl.DirectReplay(learned), symbolic.PlannedPolicy(symbolic.build_model(learned),
                                                                     planner="fast-downward")):
        first = vsl.reproduce(RecordedWorld(demo), policy, learned.calibrator())
        again = vsl.reproduce(RecordedWorld(demo), policy, learned.calibrator())
        assert first.believed_done and again.believed_done and len(again.steps) == len(first.steps) == 7

    class Blank(RecordedWorld):  # the world after six steps shows nothing that looks like the table any more
        def observe(self):
            snap = super().observe()
            if self.shown < 6:
                return snap
            return vsl.Snapshot(np.zeros_like(snap.rgb), snap.depth, snap.intrinsics)

    run = vsl.reproduce(Blank(demo), vsl.DirectReplay(learned), learned.calibrator())
    assert not run.believed_done and len(run.steps) == 7 and not run.steps[-1].executed
    assert run.message


def test_settings_round_trip_and_refuse_what_is_not_a_setting():
    import vsl

    s = vsl.Settings()
    assert vsl.Settings.from_dict(s.to_dict()) == s
    assert vsl.Settings.from_dict({"tolerances": {"same_place": 0.02}}).tolerances.same_place == 0.02
    for bad, says in (({"executive": {"max_steps": 2.5}}, "whole number"), ({"match": {"min_ncc": float("nan")}},
                      "finite"), ({"nope": {}}, "unknown setting"), ({"planning": {"planner": 3}}, "a name")):
        with pytest.raises(vsl.VslError, match=says):
            vsl.Settings.from_dict(bad)
