"""The command line: the catalogue, recording a demonstration, one-line errors with exit code 1."""

import json
import subprocess
import sys
from pathlib import Path

from vsl.cli.main import main


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "vsl", *args], capture_output=True, text=True, cwd=cwd)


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
                 if f.relative_to(root).parts[:2] != ("vsl", "cli")
                 if pattern.search(f.read_text())]
    assert offenders == []


def test_learn_writes_poses_and_overlays(hanoi_demo, tmp_path):
    out = tmp_path / "learned.json"
    r = run("learn", str(hanoi_demo), "--json", str(out))
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert len(data["operations"]) == 7
    first = data["operations"][0]
    assert {"x", "y", "theta_deg"} <= set(first["pick"]) and {"x", "y", "theta_deg"} <= set(first["place"])
    assert abs(first["pick"]["x"] - (-0.20)) < 0.005  # base1 holds the stack in the demonstration
    pictures = sorted(p.name for p in (tmp_path / "learned_overlays").iterdir())
    assert pictures == [f"op{i:02d}.png" for i in range(1, 8)]


def test_learn_reports_an_operation_that_moved_two_objects(hanoi_demo, tmp_path):
    import shutil

    folder = tmp_path / "bad"
    shutil.copytree(hanoi_demo, folder)
    m = json.loads((folder / "demo.json").read_text())
    m["operations"][1].update(post="op03_post.png", post_depth="op03_post_depth.png")
    (folder / "demo.json").write_text(json.dumps(m))
    r = run("learn", str(folder), "--json", str(tmp_path / "l.json"))
    line = one_line_error(r)
    assert "operation 2: more than one object moved" in line
    picture = tmp_path / "l_overlays" / "op02_failure.png"
    assert picture.is_file() and str(picture) in line
    assert not (tmp_path / "l.json").exists()


def test_pddl_for_a_model_learned_with_depth_from_a_colour_only_world_image(hanoi_demo, tmp_path):
    """The Hanoi demonstration learned with depth, the stacked start photographed without: the
    disks under the smallest show only their ends, and lie under it; the problem holds the
    stack, and the plan is the seven moves."""
    out = tmp_path / "pddl"
    r = run("pddl", str(hanoi_demo), "--world", str(hanoi_demo / "op01_pre.png"), "--out", str(out),
            "--json", str(tmp_path / "p.json"))
    assert r.returncode == 0, r.stderr
    init = [a.split() for a in json.loads((tmp_path / "p.json").read_text())["init"]]
    on = {a[1]: a[2] for a in init if a[0] == "on"}
    assert len(on) == 3  # three disks
    bottom = [x for x, y in on.items() if y not in on]
    assert len(bottom) == 1 and on[bottom[0]].endswith("-pad")  # one on a pad, the others each on a disk
    top = [x for x in on if x not in on.values()]
    assert len(top) == 1 and on[on[top[0]]] == bottom[0]
    r = run("plan", str(out / "domain.pddl"), str(out / "problem.pddl"))
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.strip().splitlines()) == 7


def test_pddl_then_plan_from_a_world_image(hanoi_demo, tmp_path):
    out = tmp_path / "pddl"
    r = run("pddl", str(hanoi_demo), "--world", str(hanoi_demo / "op03_pre.png"),
            "--world-depth", str(hanoi_demo / "op03_pre_depth.png"), "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert (out / "domain.pddl").is_file() and (out / "problem.pddl").is_file() and (out / "scene_graph.png").is_file()
    r = run("plan", str(out / "domain.pddl"), str(out / "problem.pddl"), "--planner", "fast-downward-opt")
    assert r.returncode == 0, r.stderr
    actions = r.stdout.strip().splitlines()
    assert len(actions) == 5 and all(a.startswith("(put-on ") for a in actions)  # two of seven already done
    r = run("plan", str(out / "domain.pddl"), str(out / "problem.pddl"), "--out", str(tmp_path / "plan.txt"))
    assert r.returncode == 0, r.stderr
    lines = (tmp_path / "plan.txt").read_text().splitlines()
    assert len(lines) == 6 and lines[-1].startswith("; cost = 5") and all(a.startswith("(put-on ") for a in lines[:5])
    from symbolic import core
    from symbolic.pddl import read_model

    domain, problem = read_model(out / "domain.pddl", out / "problem.pddl")
    steps = [(a.strip("()").split()[0], tuple(a.strip("()").split()[1:])) for a in lines[:5]]
    assert core.check_plan(domain, problem, steps).valid  # the plan file reads back as a valid plan
    line = one_line_error(run("plan", str(out / "domain.pddl"), str(out / "problem.pddl"), "--planner", "magic"))
    assert "unknown planner 'magic'" in line and "fast-downward" in line
    line = one_line_error(run("plan", str(out / "domain.pddl"), str(tmp_path / "nope.pddl")))
    assert "nope.pddl: no such PDDL file" in line


def test_demo_records_the_demonstration_that_run_learns_from(tmp_path):
    import numpy as np

    from sim.experiments.episode import EpisodeConfig, demonstrate
    from sim.taskfile import load_task
    from vsl.learning.demonstration import load_demonstration

    r = run("demo", "alphabet-ordering", "--out", str(tmp_path / "d"), "--seed", "4")
    assert r.returncode == 0, r.stderr
    saved = load_demonstration(tmp_path / "d")
    recorded = demonstrate(load_task("alphabet-ordering"), EpisodeConfig(seed=4))
    assert saved.source["seed"] == 4 and saved.source["fiducials"] == recorded.source["fiducials"]
    assert len(saved.source["fiducials"]["markers"]) >= 4
    for a, b in zip(saved.operations, recorded.operations):
        assert np.array_equal(a.pre.rgb, b.pre.rgb) and np.array_equal(a.post.rgb, b.post.rgb)
    # a learned task from the folder can recalibrate a moved camera from those fiducials
    import vsl

    assert vsl.learn_folder(tmp_path / "d").fiducials is not None


def test_learn_save_keeps_the_summary_out_of_the_demonstration(hanoi_demo, tmp_path):
    import shutil

    demo = tmp_path / "demo"
    shutil.copytree(hanoi_demo, demo)
    before = sorted(p.name for p in demo.iterdir())
    for _ in range(2):  # a second time over the first
        r = run("learn", str(demo), "--save", str(tmp_path / "learned"))
        assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in demo.iterdir()) == before  # nothing written into the demonstration
    saved = tmp_path / "learned"
    assert json.loads((saved / "learned.json").read_text())["format"].startswith("vsl-learned/")
    assert len(json.loads((saved / "summary.json").read_text())["operations"]) == 7
    assert len(list((saved / "overlays").glob("op*.png"))) == 7
    r = run("pddl", str(saved), "--world", str(demo / "op01_pre.png"), "--out", str(tmp_path / "pddl"))
    assert r.returncode == 0, r.stderr  # the saved model still loads with the summary beside it


def test_a_reader_that_goes_away_ends_the_command_quietly(tmp_path):
    """vsl check ... | head -1: the pipe closes early; no traceback, the shell's status for SIGPIPE."""
    tasks = sorted(str(p) for p in (Path(__file__).resolve().parents[1] / "sim" / "tasks").glob("*.toml"))
    child = subprocess.Popen([sys.executable, "-m", "vsl", "check", *tasks * 4], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    child.stdout.readline()
    child.stdout.close()  # as head does after its line
    err = child.stderr.read()
    assert child.wait(timeout=120) == 141 and "Traceback" not in err, err


def test_an_option_that_the_chosen_values_ignore_is_a_usage_error(tmp_path):
    """An option that does nothing without another (--seed without --generate) or with another's
    value (--problem with --mode direct) is refused with exit 2, before any work."""
    r = run("tasks", "--seed", "3")
    assert r.returncode == 2 and r.stdout == ""
    assert "--seed is for --generate; without it it would do nothing" in r.stderr
    problem = tmp_path / "p.pddl"
    problem.write_text("(define (problem p) (:domain d) (:init) (:goal (and)))")
    r = run("run", "tower-of-hanoi", "--mode", "direct", "--problem", str(problem))
    assert r.returncode == 2 and "--problem is for --mode symbolic" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr
