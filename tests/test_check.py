"""``vsl check``: every task file the project ships passes and is said in words; a broken file is
one line naming the file and the key, exit 1; ``--demonstrate`` judges the tutor's demonstration
on ground truth."""

from pathlib import Path

import pytest

from sim.taskfile import catalogue
from vsl.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = sorted(str(p) for p in (ROOT / "docs" / "examples").glob("*.toml"))
CRATE = (ROOT / "docs" / "examples" / "crate-and-cups.toml").read_text(encoding="utf-8")


def errors(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip()]


def test_every_built_in_task_and_every_example_passes(capsys):
    names = list(catalogue()) + EXAMPLES
    assert len(names) >= 11
    assert main(["check", *names]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    for name in names:
        assert f"{name}: a valid task file" in out
    assert out.rstrip().endswith(f"{len(names)} of {len(names)} task files passed")


def test_a_task_is_said_in_words_with_sizes_in_millimetres(capsys):
    assert main(["check", "tower-of-hanoi"]) == 0
    out = " ".join(capsys.readouterr().out.split())  # wrapped lines joined
    assert "base1: box 140 x 90 x 4 mm (blobs #e0d090) at (-200, 20) mm, 0 deg" in out
    assert "large: box 100 x 40 x 20 mm (blobs #c04030), 0.1 kg, the same every 180 deg of turn" in out
    assert "the tutor's 7 operations: 1. small onto base2; 2. medium onto base3;" in out
    assert "off the table: xlarge, tiny" in out
    assert "base1, base2, base3 at random in x -280..280 mm, y" in out
    assert "within 15 mm, 8 deg and 6 mm of height" in out
    assert "variant user-intervention" in out and "the tutor, before the robot's first turn: small onto base3" in out
    assert "capabilities: relative-positioning, absolute-positioning, turn-taking, user-intervention" in out
    assert main(["check", "animals-vs-machines"]) == 0
    words = " ".join(capsys.readouterr().out.split())
    assert "cat beside animal-bin at (-40, 0) mm in its frame" in words
    assert "the robot classifies each thing it sees" in words
    assert "off the table at the start (in the tutor's hands): cat, car, frog, robot" in words


@pytest.mark.parametrize("old,new,expect", [
    ('name = "cup"\n', '', "objects[1].name: missing"),
    ('box = [0.07, 0.05, 0.03]', 'box = [0.07, -0.05, 0.03]', "objects[0].shape.box: expected 3 positive numbers "
     "(metres), got [0.07, -0.05, 0.03]"),
    ('{ object = "cup", on = "crate" }', '{ object = "cup", on = "crates" }',
     "demonstration.operations[1].on: unknown body 'crates'"),
])
def test_a_broken_file_is_one_line_naming_the_file_and_the_key(tmp_path, capsys, old, new, expect):
    assert old in CRATE
    path = tmp_path / "broken.toml"
    path.write_text(CRATE.replace(old, new, 1), encoding="utf-8")
    assert main(["check", str(path)]) == 1
    out, err = capsys.readouterr()
    (line,) = errors(err)
    assert line.startswith(f"vsl: error: {path}: {expect}"), line
    assert "a valid task file" not in out


def test_one_broken_file_among_good_ones_fails_the_whole_check(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(CRATE.replace('name = "crate"\n', 'name = "crate"\nsymmetry_deg = 400\n', 1), encoding="utf-8")
    assert main(["check", "domino", str(bad), "tall-tower"]) == 1
    out, err = capsys.readouterr()
    assert errors(err) == [f"vsl: error: {bad}: objects[0].symmetry_deg: expected a yaw period in (0, 360] degrees"]
    assert "domino: a valid task file" in out and "tall-tower: a valid task file" in out
    assert "2 of 3 task files passed" in out


def test_the_demonstration_is_judged_on_ground_truth(tmp_path, capsys):
    assert main(["check", str(ROOT / "docs" / "examples" / "crate-and-cups.toml"), "--demonstrate"]) == 0
    out = capsys.readouterr().out
    assert "seed 0: the tutor's demonstration reaches the task's success on ground truth (3 of 3 relations hold" in out
    assert "every reproduction start is laid out" in out
    # success that the demonstration does not reach (the cup was put on the crate), and a region too small
    wrong = tmp_path / "wrong.toml"
    wrong.write_text(CRATE.replace('object = "cup"\nsupport = "crate"', 'object = "cup"\nsupport = "tray"')
                     .replace("region = [-0.27, 0.04, 0.10, 0.22]", "region = [-0.27, 0.04, -0.17, 0.12]"),
                     encoding="utf-8")
    assert main(["check", str(wrong), "--demonstrate", "-q"]) == 1
    out, err = capsys.readouterr()
    lines = errors(err)
    assert len(lines) == 2, err
    assert lines[0].startswith(f"vsl: error: {wrong}: seed 0: the tutor's demonstration does not reach the task's "
                               "success: on cup tray: ")
    assert "mm in height" in lines[0]
    assert lines[1].startswith(f"vsl: error: {wrong}: seed 0: reproduction.start: could not lay out crate, cup, block")
