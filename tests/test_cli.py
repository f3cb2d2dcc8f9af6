"""The command line: the catalogue, recording a demonstration, one-line errors with exit code 1."""

import json
import subprocess
import sys

import pytest

from vsl.cli import main


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "vsl.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_tasks_lists_the_catalogue(capsys):
    assert main(["tasks"]) == 0
    out = capsys.readouterr().out
    names = [line.split()[0] for line in out.strip().splitlines()]
    assert {"tower-of-hanoi", "alphabet-ordering", "roof-placement"} <= set(names)
    assert names == sorted(names)
    assert all(len(line.split("  ", 1)) == 2 for line in out.strip().splitlines())


def test_demo_writes_a_demonstration(tmp_path):
    r = run("demo", "tower-of-hanoi", "--out", str(tmp_path / "d"), "--resolution", "640x480", "--seed", "3")
    assert r.returncode == 0, r.stderr
    manifest = json.loads((tmp_path / "d" / "demo.json").read_text())
    assert len(manifest["operations"]) == 7
    assert manifest["calibration"]["intrinsics"]["width"] == 640
    assert manifest["source"]["seed"] == 3
    assert "7 operations, 14 images" in r.stdout


def one_line_error(r):
    lines = [line for line in r.stderr.strip().splitlines() if not line.startswith(("b3", "pybullet build", "argv"))]
    assert r.returncode == 1
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("vsl: error: ")
    assert "Traceback" not in r.stderr
    return lines[0]


def test_unknown_task_is_one_line(tmp_path):
    line = one_line_error(run("demo", "no-such-task", "--out", str(tmp_path / "d")))
    assert "unknown task 'no-such-task'" in line
    assert not (tmp_path / "d").exists()


def test_malformed_task_file_is_one_line_and_writes_nothing(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\ndescription = "y"\n[[objects]]\nname = "a"\nshape = { box = [1, 2] }\n')
    line = one_line_error(run("demo", str(bad), "--out", str(tmp_path / "d")))
    assert "bad.toml: objects[0].shape.box: expected 3 positive numbers" in line
    assert not (tmp_path / "d").exists()


def test_bad_resolution_is_rejected(tmp_path):
    r = run("demo", "tower-of-hanoi", "--out", str(tmp_path / "d"), "--resolution", "big")
    assert r.returncode != 0 and "WIDTHxHEIGHT" in r.stderr
    assert not (tmp_path / "d").exists()


def test_vsl_and_symbolic_never_import_the_simulator():
    import pathlib
    import re

    root = pathlib.Path(__file__).resolve().parents[1]
    pattern = re.compile(r"^\s*(import pybullet|from pybullet|import sim\b|from sim[ .])", re.M)
    offenders = [str(f.relative_to(root)) for pkg in ("vsl", "symbolic") for f in (root / pkg).rglob("*.py")
                 if f.name != "cli.py" or f.parent.name != "vsl"
                 if pattern.search(f.read_text())]
    assert offenders == []
