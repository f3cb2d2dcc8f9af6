"""Task files: the catalogue loads, malformed files are reported with file, key and reason."""

import math

import pytest

from sim.taskfile import catalogue, load_task, load_task_file, parse_task
from sim.taskspec import Placement, Sample
from vsl.errors import TaskFileError

MINIMAL = """
name = "t"
description = "d"
[[landmarks]]
name = "pad"
shape = { box = [0.1, 0.1, 0.004] }
look = { pattern = "blobs", color = "#aabbcc" }
pose = [0, 0, 0]
[[objects]]
name = "a"
shape = { box = [0.05, 0.04, 0.02] }
look = { pattern = "letter", text = "A" }
[demonstration]
start = [ { object = "a", at = [0.15, 0.1, 0] } ]
operations = [ { object = "a", on = "pad" } ]
[reproduction]
start = [ { sample = ["a"], region = [0.1, 0.05, 0.25, 0.2], yaw = [-30, 30] } ]
[[success]]
relation = "on"
object = "a"
support = "pad"
"""


def test_catalogue_lists_hanoi_with_description():
    cat = catalogue()
    assert "tower-of-hanoi" in cat
    assert "disk" in cat["tower-of-hanoi"]


def test_hanoi_is_fully_defined():
    t = load_task("tower-of-hanoi")
    # three disks demonstrated, and two more for the variants with more disks than shown
    assert [o.name for o in t.objects] == ["large", "medium", "small", "xlarge", "tiny"]
    sizes = {o.name: o.shape.extent[0] for o in t.objects}
    assert sizes["xlarge"] > sizes["large"] > sizes["medium"] > sizes["small"] > sizes["tiny"]
    assert {v.name for v in t.variants} == {"user-intervention", "four-disks", "five-disks"}
    assert t.variant("four-disks").start[1] == Placement("xlarge", on="base1")
    assert len(t.demo_operations) == 7
    assert all(isinstance(op, Placement) for op in t.demo_operations)
    assert t.demo_operations[0] == Placement("small", on="base2")
    assert isinstance(t.repro_start[0], Sample)
    assert {s.reference for s in t.success} == {"base2", "large", "medium"}


def test_minimal_parses_with_defaults():
    t = parse_task(MINIMAL, "t.toml")
    assert t.objects[0].mass == pytest.approx(0.1)
    assert t.objects[0].symmetry == pytest.approx(2 * math.pi)
    assert t.scoring.xy_tol > 0


@pytest.mark.parametrize("old,new,expect", [
    ('shape = { box = [0.05, 0.04, 0.02] }', 'shape = { box = [0.05, 0.04] }', "objects[0].shape.box: expected 3 positive numbers"),
    ('shape = { box = [0.05, 0.04, 0.02] }', 'shape = { box = [0.05, -0.04, 0.02] }', "objects[0].shape.box"),
    ('look = { pattern = "letter", text = "A" }', 'look = { pattern = "zebra" }', "objects[0].look.pattern: unknown pattern 'zebra'"),
    ('color = "#aabbcc"', 'color = "blue"', "landmarks[0].look.color: expected a colour"),
    ('{ object = "a", on = "pad" }', '{ object = "b", on = "pad" }', "demonstration.operations[0].object: unknown body 'b'"),
    ('{ object = "a", on = "pad" }', '{ object = "a" }', "demonstration.operations[0]: a placement needs exactly one of"),
    ('relation = "on"', 'relation = "under"', "success[0].relation: unknown relation 'under'"),
    ('name = "pad"', 'name = "a"', "duplicate body name 'a'"),
    ('pose = [0, 0, 0]', 'pose = [0, 0]', "landmarks[0].pose: expected 3 numbers"),
    ('description = "d"', 'description = "d"\ncolour = 3', "colour: unknown key"),
    ('description = "d"', '', "description: missing"),
    ('name = "a"', 'name = ""', "objects[0].name: expected a name of letters, digits, '-' and '_'"),
    ('name = "pad"', 'name = "two words"', "landmarks[0].name: expected a name of letters, digits"),
    ('name = "a"', 'name = "a(b)"', "objects[0].name: expected a name of letters, digits"),
    ('at = [0.15, 0.1, 0]', 'at = [0.15, 0.1, 0], offset = [0, 0, 0]', "demonstration.start[0].offset: an offset "
     "goes with 'on' or 'near'"),
    # what is moved or judged must be on the table
    ('start = [ { object = "a", at = [0.15, 0.1, 0] } ]', '', "demonstration.operations[0].object: 'a' is not on "
     "the table when the tutor moves 'a'"),
    ('start = [ { sample = ["a"], region = [0.1, 0.05, 0.25, 0.2], yaw = [-30, 30] } ]', '',
     "success[0].object: 'a' is not on the table in the reproduction that starts from reproduction.start"),
])
def test_malformed_file_names_file_key_and_reason(old, new, expect):
    assert old in MINIMAL
    with pytest.raises(TaskFileError) as e:
        parse_task(MINIMAL.replace(old, new, 1), "bad.toml")
    assert str(e.value).startswith("bad.toml: ")
    assert expect in str(e.value)


def test_what_the_tutor_brings_in_counts_as_on_the_table_and_what_is_hidden_does_not():
    brought = MINIMAL.replace('[reproduction]', '[reproduction]\nhidden = ["a"]\n'
                              'tutor = [ { after = 0, object = "a", at = [0.1, 0.1, 0] } ]')
    assert parse_task(brought, "t.toml").interaction.hidden == ("a",)
    with pytest.raises(TaskFileError, match=r"^t.toml: success\[0\].object: 'a' is not on the table"):
        parse_task(MINIMAL.replace('[reproduction]', '[reproduction]\nhidden = ["a"]'), "t.toml")


def test_a_variant_is_checked_against_its_own_start():
    variant = MINIMAL + ('[[variants]]\nname = "v"\nstart = [ { object = "a", on = "b" } ]\n')
    with pytest.raises(TaskFileError, match=r"variants\[0\].start\[0\].on: unknown body 'b'"):
        parse_task(variant, "t.toml")
    stacked = MINIMAL.replace('name = "a"', 'name = "b"').replace('"a"', '"b"') + """
[[objects]]
name = "a"
shape = { box = [0.05, 0.04, 0.02] }
look = { pattern = "letter", text = "A" }
[[variants]]
name = "v"
start = [ { object = "a", on = "b" } ]
"""
    with pytest.raises(TaskFileError, match=r"variants\[0\].start\[0\].on: 'b' is not on the table yet"):
        parse_task(stacked, "t.toml")


def test_invalid_toml_and_missing_file(tmp_path):
    with pytest.raises(TaskFileError, match="not valid TOML"):
        parse_task("name = ", "broken.toml")
    with pytest.raises(TaskFileError, match="nope.toml: no such task file"):
        load_task_file(tmp_path / "nope.toml")
    with pytest.raises(TaskFileError, match="unknown task 'nope'.*tower-of-hanoi"):
        load_task("nope")
