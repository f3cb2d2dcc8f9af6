"""The task generator: its draws are deterministic and read back as task files, its check
refuses tasks that cannot be done (out of reach, overlapping, falling, a goal the tutor does
not reach), its knobs are set from text, and vsl compare takes the folder it writes."""

import math
import re

import numpy as np
import pytest

from sim.generator import FAMILIES, Knobs, generate, generate_one, set_knob
from sim.generator_check import check_task_text
from sim.generator_draw import GOAL_REGION, START_REGION, placed, separated
from sim.generator_places import draw_task
from sim.taskfile import parse_task
from vsl.cli.main import main
from vsl.errors import VslError

BASE = """name = "hand-made"
description = "one box onto a pad"
capabilities = ["relative-positioning"]

[[landmarks]]
name = "pad1"
shape = {{ box = [0.12, 0.09, 0.004] }}
look = {{ pattern = "blobs", color = "#a0b0c0", seed = 3 }}
pose = [{pad}, 0.02, 10]

[[objects]]
name = "box1"
shape = {{ box = [{box}] }}
look = {{ pattern = "stripes", color = "#c04040", seed = 4 }}
symmetry_deg = 180

[[objects]]
name = "box2"
shape = {{ box = [0.05, 0.04, 0.02] }}
look = {{ pattern = "blobs", color = "#40c040", seed = 5 }}
symmetry_deg = 180

[demonstration]
start = [ {{ sample = ["box1", "box2"], region = [0.03, -0.15, 0.27, 0.21], yaw = [-45, 45], gap = 0.03 }} ]
operations = [ {{ object = "box1", on = "pad1" }}, {{ object = "box2", {second} }} ]

[reproduction]
start = [ {{ sample = ["box1", "box2"], region = [0.03, -0.15, 0.27, 0.21], yaw = [-80, 80], gap = 0.03 }} ]

[[success]]
relation = "on"
object = "box1"
support = "pad1"

[[success]]
relation = "{relation}"
object = "box2"
{reference}
"""


def _task(pad="-0.15", box="0.05, 0.04, 0.02", second='near = "pad1", offset = [0, 0.1, 0]', relation="near",
          reference='ref = "pad1"\noffset = [0, 0.1, 0]'):
    return BASE.format(pad=pad, box=box, second=second, relation=relation, reference=reference)


def test_a_task_that_can_be_done_passes_its_check():
    assert check_task_text(_task(), "hand-made") == []


@pytest.mark.parametrize("change, words", [
    (dict(pad="-0.62"), "out of the arm's reach"),  # the pad off the arm's side of the table
    (dict(second='near = "pad1", offset = [0.02, 0, 0]'), "overlaps pad1"),  # beside the pad, but on it
    (dict(box="0.05, 0.04, 0.02", second='on = "box1", offset = [0.045, 0, 0]'), "does not stay"),  # falls off
    (dict(relation="on", reference='support = "box1"'), "do not reach the task's success"),  # the goal says another
])
def test_a_task_that_cannot_be_done_is_refused(change, words):
    problems = check_task_text(_task(**change), "hand-made")
    assert problems and any(words in p for p in problems), problems


def test_every_family_draws_tasks_that_read_back_with_goals_apart_from_the_starts():
    for k, (family, knobs) in enumerate(FAMILIES.items()):
        drawn = 0
        for attempt in range(6):
            draw = draw_task(f"{family}-0-{k:03d}", family, knobs, np.random.default_rng([7, k, attempt]), 7)
            if draw is None:
                continue
            drawn += 1
            task = parse_task(draw.text, draw.name)
            assert knobs.objects[0] <= len(task.objects) <= knobs.objects[1]
            assert {r.object for r in task.success} == {o.name for o in task.objects}
            for lm in task.landmarks:
                poly = placed(lm.shape.polygon, lm.pose)
                assert poly[:, 0].max() <= GOAL_REGION[2] and poly[:, 0].min() >= GOAL_REGION[0]
            for o in task.objects:  # a gripper takes every object across some side
                assert min(o.shape.extent) <= 0.055 and o.shape.height >= 0.01
        assert drawn >= 3, family
    assert START_REGION[0] > GOAL_REGION[2]


def test_twins_look_alike_and_are_interchangeable():
    knobs = set_knob(set_knob(FAMILIES["twins"], "twins=1"), "objects=4-4")
    draw = next(d for a in range(10) if (d := draw_task("t", "twins", knobs, np.random.default_rng([1, a]), 1)))
    task = parse_task(draw.text, "t")
    assert len(task.interchangeable) >= 2
    for group in task.interchangeable:
        looks = {(task.object(n).look, tuple(task.object(n).shape.polygon.ravel())) for n in group
                 if n in {o.name for o in task.objects}}
        assert len(looks) <= 1


def test_generation_is_deterministic_and_checked(tmp_path):
    a = generate(3, 11, tmp_path / "a", families=["simple", "towers", "slots"])
    b = generate(3, 11, tmp_path / "b", families=["simple", "towers", "slots"])
    assert [g.name for g in a] == ["simple-11-000", "towers-11-001", "slots-11-002"]
    for x, y in zip(a, b):
        assert x.path.read_text() == y.path.read_text()
        assert check_task_text(x.path.read_text(), x.name) == []
    assert a[0].path.read_text() != generate(1, 12, tmp_path / "c", families=["simple"])[0].path.read_text()


def test_a_draw_that_fails_its_check_is_drawn_again():
    calls = []

    def check(text, name):
        calls.append(text)
        return ["refused"] if len(calls) < 3 else []

    draw, attempts = generate_one(0, 5, "simple", FAMILIES["simple"], check=check)
    assert attempts == 3 and draw.text == calls[-1] and len(set(calls)) == 3
    with pytest.raises(VslError, match="no draw passed its check in 4 attempts"):
        generate_one(0, 5, "simple", FAMILIES["simple"], max_attempts=4, check=lambda t, n: ["never"])


def test_knobs_are_set_from_text():
    k = Knobs()
    assert set_knob(k, "objects=3-5").objects == (3, 5)
    assert set_knob(k, "shapes=box,L").shapes == ("box", "L")
    assert set_knob(k, "twins=0.5").twins == 0.5
    assert set_knob(k, "towers=3").towers == 3
    assert math.isclose(set_knob(k, "slot-turn=20").slot_turn, 20.0)
    for bad in ("colour=red", "objects=5-3", "twins=1.5", "shapes=sphere", "pads=0-1", "towers=x"):
        with pytest.raises(VslError):
            set_knob(k, bad)


def test_vsl_tasks_generate_then_compare_reads_the_folder(tmp_path, capsys):
    out = tmp_path / "gen"
    assert main(["tasks", "--generate", "2", "--seed", "3", "--out", str(out), "--families", "simple",
                 "--set", "objects=2-2", "--set", "pads=1-1"]) == 0
    said = capsys.readouterr().out
    assert re.search(r"wrote 2 task files in .*gen/ \(2 simple\)", said), said
    names = sorted(p.name for p in out.glob("*.toml"))
    assert names == ["simple-3-000.toml", "simple-3-001.toml"]
    from sim.experiments.study import check_study

    tasks = check_study([str(out)], 1, ["standard"], ["direct"])
    assert [t.name for t in tasks] == ["simple-3-000", "simple-3-001"]
    with pytest.raises(VslError, match="no task file"):
        check_study([str(tmp_path)], 1, ["standard"], ["direct"])


def test_usage_errors_of_generate(tmp_path, capsys):
    for argv in (["tasks", "--generate", "2", "--out", str(tmp_path), "--set", "foo=1"],
                 ["tasks", "--generate", "2", "--out", str(tmp_path), "--families", "nope"],
                 ["tasks", "--generate", "0", "--out", str(tmp_path)]):
        with pytest.raises(SystemExit) as e:
            main(argv)
        assert e.value.code == 2
    assert main(["tasks", "--generate", "2"]) == 1
    assert "give --out DIR" in capsys.readouterr().err
    with pytest.raises(SystemExit) as e:  # --out without --generate would do nothing: a usage error
        main(["tasks", "--out", str(tmp_path)])
    assert e.value.code == 2 and "--out is for --generate" in capsys.readouterr().err


def test_generated_footprints_are_apart():
    for a in range(5):
        draw = draw_task("s", "slots", FAMILIES["slots"], np.random.default_rng([3, a]), 3)
        if draw is None:
            continue
        task = parse_task(draw.text, "s")
        ops = {op.object: op for op in task.demo_operations}
        near = [o for o in task.objects if ops[o.name].near]
        pads = {lm.name: lm.pose for lm in task.landmarks}
        for o in near:
            op = ops[o.name]
            if op.near in pads:
                x, y, yaw = pads[op.near]
                dx, dy, dyaw = op.offset
                c, s = math.cos(yaw), math.sin(yaw)
                pose = (x + c * dx - s * dy, y + s * dx + c * dy, yaw + dyaw)
                pad = task.landmark(op.near)
                assert separated(placed(o.shape.polygon, pose), placed(pad.shape.polygon, pad.pose), 0.009)


def test_a_slot_beside_a_pad_is_clearly_nearer_that_pad_than_any_other():
    """Seen once, a thing put as near one pad as another does not say which it was put beside (the
    learner takes the nearest): 14 of 200 tasks of the seed-2 study did, and failed in every mode."""
    from sim.generator_places import NEARER, _to_outline

    checked = 0
    for family in ("mixed", "shapes", "small"):
        for a in range(8):
            draw = draw_task("s", family, FAMILIES[family], np.random.default_rng([5, a]), 5)
            if draw is None:
                continue
            task = parse_task(draw.text, "s")
            pads = {lm.name: lm for lm in task.landmarks}
            if len(pads) < 2:
                continue
            for op in task.demo_operations:
                if not op.near or op.near not in pads:
                    continue
                x, y, yaw = pads[op.near].pose
                dx, dy, _ = op.offset
                c, s = math.cos(yaw), math.sin(yaw)
                centre = np.array([x + c * dx - s * dy, y + s * dx + c * dy])
                d = {n: _to_outline(centre, placed(lm.shape.polygon, lm.pose)) for n, lm in pads.items()}
                assert d[op.near] <= NEARER * min(v for n, v in d.items() if n != op.near) + 1e-9
                checked += 1
    assert checked >= 5


def test_the_distance_to_an_outline():
    from sim.generator_places import _to_outline

    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert _to_outline(np.array([0.5, 0.5]), square) == 0.0
    assert _to_outline(np.array([2.0, 0.5]), square) == pytest.approx(1.0)
    assert _to_outline(np.array([2.0, 2.0]), square) == pytest.approx(math.sqrt(2))
