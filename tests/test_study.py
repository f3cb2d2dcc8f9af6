"""The study of `vsl compare`: numbers from hand-made episodes, its files and pictures, its errors."""

import csv
import io
import json
import subprocess
import sys

import cv2
import pytest

from sim.experiments.charts import representative_pick_place
from sim.experiments.report import (CSV_COLUMNS, capabilities_csv, capability_matrix, paper_lines, paper_table_4_1,
                                    results_csv, results_markdown, write_charts, write_tables)
from sim.experiments.study import Job, ProgressBar, StudyTask, jobs_for, knows_variant, run_job
from sim.experiments.summary import differences, pivot_table, summarise, wilson

HANOI_CAPS = ["relative-positioning", "absolute-positioning", "turn-taking", "user-intervention"]
CAPS = {"tower-of-hanoi": HANOI_CAPS, "alphabet-ordering": ["relative-positioning", "absolute-positioning"],
        "roof-placement": ["relative-positioning"]}


def ep(task="tower-of-hanoi", mode="symbolic", seed=0, variant="standard", success=True, ops=(True, True),
       planning=0.0, wall=10.0, **extra):
    operations = [{"operation": k + 1, "succeeded": ok, "believed": ok, "reason": "" if ok else "missed",
                   "command": {"pick": {"x": -0.2, "y": 0.02, "z": 0.03, "theta_deg": 10.0},
                               "place": {"x": 0.0, "y": 0.02, "z": 0.05, "theta_deg": 90.0}}}
                  for k, ok in enumerate(ops)]
    return {"task": task, "mode": mode, "seed": seed, "variant": variant, "success": success,
            "operations": operations, "score": {}, "reproduction": {"planning_s": planning} if mode == "symbolic" else {},
            "timings": {"wall_s": wall}, **extra}


def broken(task="tower-of-hanoi", mode="direct", seed=0, variant="standard"):
    return {"task": task, "mode": mode, "seed": seed, "variant": variant, "success": False,
            "error": "RuntimeError: boom", "operations": [], "timings": {}, "reproduction": {}}


def study_of(episodes, seeds=2, modes=("symbolic", "direct")):
    tasks = list(dict.fromkeys(e["task"] for e in episodes))
    return {"summary": summarise(episodes), "episodes": episodes, "tasks": {t: CAPS[t] for t in tasks},
            "seeds": seeds, "variants": list(dict.fromkeys(e["variant"] for e in episodes)), "modes": list(modes)}


# ============================================================================ numbers

def test_wilson_interval_against_known_values():
    lo, hi = wilson(17, 20)
    assert lo == pytest.approx(0.6396, abs=1e-4) and hi == pytest.approx(0.9476, abs=1e-4)
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(0.2775, abs=1e-4)
    assert wilson(20, 20)[1] == 1.0 and wilson(20, 20)[0] == pytest.approx(0.8389, abs=1e-4)
    assert wilson(0, 0) == (0.0, 1.0)


def test_summary_rows_count_episodes_operations_and_times():
    episodes = [ep(seed=0, planning=0.2, wall=10.0), ep(seed=0, mode="direct", ops=(True, False), success=False,
                                                       wall=6.0),
                ep(seed=1, planning=0.4, wall=14.0, ops=(True, True, True)), broken(seed=1)]
    rows = summarise(episodes)
    assert [(r["task"], r["mode"], r["variant"]) for r in rows] == [
        ("tower-of-hanoi", "symbolic", "standard"), ("tower-of-hanoi", "direct", "standard")]
    sym, direct = rows
    assert (sym["episodes"], sym["successes"], sym["success_rate"]) == (2, 2, 1.0)
    assert sym["ci95"] == pytest.approx(list(wilson(2, 2)))
    assert (sym["operations_failed"], sym["operations_total"], sym["mean_operations"]) == (0, 5, 2.5)
    assert sym["planning_s"] == pytest.approx(0.3) and sym["wall_s"] == pytest.approx(12.0)
    # the broken episode is a failed episode with no operations; it has no wall time to average
    assert (direct["episodes"], direct["successes"], direct["broken"]) == (2, 0, 1)
    assert (direct["operations_failed"], direct["operations_total"], direct["mean_operations"]) == (1, 2, 1.0)
    assert direct["planning_s"] == 0.0 and direct["wall_s"] == pytest.approx(6.0)


def test_rows_keep_the_order_of_the_study_and_the_difference_is_in_points():
    episodes = [ep("tower-of-hanoi", "symbolic", 0), ep("tower-of-hanoi", "direct", 0, success=False),
                ep("tower-of-hanoi", "symbolic", 1), ep("tower-of-hanoi", "direct", 1),
                ep("alphabet-ordering", "symbolic", 0, success=False), ep("alphabet-ordering", "direct", 0),
                ep("alphabet-ordering", "symbolic", 0, "noise"), ep("alphabet-ordering", "direct", 0, "noise")]
    rows = summarise(episodes)
    assert [(r["task"], r["variant"], r["mode"]) for r in rows] == [
        ("tower-of-hanoi", "standard", "symbolic"), ("tower-of-hanoi", "standard", "direct"),
        ("alphabet-ordering", "standard", "symbolic"), ("alphabet-ordering", "standard", "direct"),
        ("alphabet-ordering", "noise", "symbolic"), ("alphabet-ordering", "noise", "direct")]
    d = {(x["task"], x["variant"]): x["difference_pp"] for x in differences(rows)}
    assert d == {("tower-of-hanoi", "standard"): pytest.approx(50.0),
                 ("alphabet-ordering", "standard"): pytest.approx(-100.0),
                 ("alphabet-ordering", "noise"): pytest.approx(0.0)}
    md = results_markdown(study_of(episodes))
    assert "| tower-of-hanoi | standard | 100 % | 50 % | +50 pp |" in md
    assert "| alphabet-ordering | standard | 0 % | 100 % | -100 pp |" in md


def test_results_csv_has_one_row_per_task_mode_and_variant():
    episodes = [ep(seed=s, mode=m, success=(s == 0)) for s in range(3) for m in ("symbolic", "direct")]
    table = list(csv.DictReader(io.StringIO(results_csv(summarise(episodes)))))
    assert tuple(table[0]) == CSV_COLUMNS
    assert [(r["task"], r["mode"], r["variant"]) for r in table] == [
        ("tower-of-hanoi", "symbolic", "standard"), ("tower-of-hanoi", "direct", "standard")]
    r = table[0]
    lo, hi = wilson(1, 3)
    assert (r["episodes"], r["successes"]) == ("3", "1")
    assert float(r["success_rate"]) == pytest.approx(1 / 3, abs=1e-4)
    assert float(r["ci95_low"]) == pytest.approx(lo, abs=1e-4) and float(r["ci95_high"]) == pytest.approx(hi, abs=1e-4)
    assert (r["operations_failed"], r["operations_total"], r["broken"]) == ("0", "6", "0")


def test_a_broken_episode_is_a_failed_episode():
    r = run_job(Job("nonsense", "nonsense.toml", "name = [", "direct", 0, "standard"))
    assert r["success"] is False and "nonsense.toml: not valid TOML" in r["error"]
    assert r["task"] == "nonsense" and r["key"] == Job("nonsense", "x", "name = [", "direct", 0, "standard").key
    assert summarise([r])[0]["successes"] == 0


def test_progress_bar_in_place_on_a_terminal_and_by_tenths_otherwise():
    clock = iter(range(0, 1000, 2)).__next__  # every reading 2 s later
    log = io.StringIO()
    bar = ProgressBar("study", log, clock=clock, tty=False)
    for k in range(1, 21):
        bar(k, 20)
    lines = log.getvalue().splitlines()
    assert len(lines) == 10 and lines[-1].startswith("study [") and " 20/20 100 %" in lines[-1]
    assert "2/20  10 %" in lines[0] and "elapsed 0:02" in lines[0] and "ETA 0:18" in lines[0]
    tty = io.StringIO()
    bar = ProgressBar("study", tty, tty=True)
    for k in range(1, 4):
        bar(k, 3)
    out = tty.getvalue()
    assert out.count("\r") == 3 and out.endswith("\n") and out.count("\n") == 1


def test_jobs_pair_the_modes_of_a_seed_and_a_task_runs_only_variants_it_knows():
    from types import SimpleNamespace

    plain = SimpleNamespace(variant=lambda name: None, variants=(), name="a")
    own = SimpleNamespace(variant=lambda name: object() if name == "turns" else None, name="b")
    assert knows_variant(plain, "noise") and not knows_variant(plain, "turns") and knows_variant(own, "turns")
    tasks = [StudyTask("a", "text a", plain), StudyTask("b.toml", "text b", own)]
    jobs = jobs_for(tasks, 2, ["standard", "turns"], ["symbolic", "direct"])
    arm = lambda j: (j.task, j.mode, j.seed, j.variant)  # noqa: E731
    assert [arm(j) for j in jobs[:4]] == [("a", "symbolic", 0, "standard"), ("a", "direct", 0, "standard"),
                                          ("a", "symbolic", 1, "standard"), ("a", "direct", 1, "standard")]
    assert {j.variant for j in jobs if j.task == "a"} == {"standard"} and len([j for j in jobs if j.task == "b"]) == 8
    assert jobs[0].text == "text a" and jobs[0].planner == "fast-downward-opt" and jobs[1].planner == ""
    # each job's key is its own, and stays the same for the same job
    assert len({j.key for j in jobs}) == len(jobs) and jobs[0].key == jobs_for(tasks, 1, ["standard"], ["symbolic"])[0].key


def test_planners_are_columns_and_direct_replay_runs_once():
    from types import SimpleNamespace

    task = StudyTask("a", "text", SimpleNamespace(variant=lambda name: None, variants=(), name="a"))
    jobs = jobs_for([task], 1, ["standard"], ["symbolic", "direct"], ["pyperplan", "fast-downward"])
    assert [(j.mode, j.planner) for j in jobs] == [("symbolic", "pyperplan"), ("symbolic", "fast-downward"),
                                                  ("direct", "")]
    episodes = [ep(planner="pyperplan"), ep(planner="fast-downward", success=False), ep(mode="direct"),
                ep(seed=1, planner="pyperplan"), ep(seed=1, planner="fast-downward"), ep(seed=1, mode="direct")]
    rows = summarise(episodes)
    assert [(r["mode"], r["planner"], r["successes"]) for r in rows] == [
        ("symbolic", "pyperplan", 2), ("symbolic", "fast-downward", 1), ("direct", "", 2)]
    assert [d["difference_pp"] for d in differences(rows)] == [0.0, -50.0]
    pivot = pivot_table(rows).splitlines()
    assert pivot[0] == ("| task | symbolic (pyperplan) · standard | symbolic (fast-downward) · standard | "
                        "direct · standard |")
    assert pivot[2] == "| tower-of-hanoi | 2/2 | 1/2 | 2/2 |"


# ============================================================================ capabilities

def test_capability_matrix_ticks_only_a_success_that_exercised_it():
    episodes = [
        # Hanoi: the standard start exercises positioning and turn-taking; the intervention fails
        ep(exercised=["relative-positioning", "absolute-positioning", "turn-taking"]),
        ep(mode="direct", success=False, exercised=["relative-positioning", "user-intervention"]),
        ep(variant="intervention", success=False, exercised=["relative-positioning", "user-intervention"]),
        # alphabet: no "exercised" key, so its task file's capabilities; one success
        ep("alphabet-ordering", success=False), ep("alphabet-ordering", mode="direct"),
        # roof: exercised, never succeeded
        ep("roof-placement", success=False), broken("roof-placement"),
    ]
    m = capability_matrix(episodes, CAPS)
    assert list(m) == ["relative-positioning", "absolute-positioning", "classification", "turn-taking",
                       "user-intervention"]
    col = lambda t: "".join(m[c][t] for c in m)  # noqa: E731
    assert col("tower-of-hanoi") == "✓✓−✓✗"
    assert col("alphabet-ordering") == "✓✓−−−"
    assert col("roof-placement") == "✗−−−−"
    text = capabilities_csv(m).splitlines()
    assert text[0] == "capability,tower-of-hanoi,alphabet-ordering,roof-placement"
    assert text[5] == "user-intervention,✗,−,−"


def test_the_matrix_against_the_papers_table_4_1():
    assert list(paper_table_4_1) == ["animal-puzzle", "alphabet-ordering", "tower-of-hanoi", "animals-vs-machines",
                                     "domino"]
    rows = {"relative-positioning": "✓✓✓−✓", "absolute-positioning": "−✓✓−−", "classification": "−−−✓−",
            "turn-taking": "−−✓✓✓", "user-intervention": "−−✓✓✓"}
    for cap, ticks in rows.items():
        assert "".join("✓" if paper_table_4_1[t][cap] else "−" for t in paper_table_4_1) == ticks
    good = [ep(), ep("alphabet-ordering"), ep("roof-placement")]
    lines = paper_lines(capability_matrix(good, CAPS))
    assert lines == ["tower-of-hanoi: matches the paper's Table 4.1",
                     "alphabet-ordering: matches the paper's Table 4.1",
                     "roof-placement: not in the paper's Table 4.1"]
    bad = [ep(exercised=HANOI_CAPS[:3]), ep(success=False, exercised=["user-intervention"])]
    lines = paper_lines(capability_matrix(bad, CAPS))
    assert lines == ["tower-of-hanoi: differs from the paper's Table 4.1: user-intervention ✗ here, ✓ in the paper"]


# ============================================================================ files and pictures

def test_tables_and_charts_are_written(tmp_path):
    episodes = [ep(seed=s, mode=m, success=(m == "symbolic" or s == 0)) for s in range(2)
                for m in ("symbolic", "direct")]
    episodes += [ep("alphabet-ordering", seed=s, mode=m) for s in range(2) for m in ("symbolic", "direct")]
    study = study_of(episodes)
    out = tmp_path / "new" / "report"
    written = write_tables(out, study) + write_charts(out, study)
    names = {p.name for p in written}
    assert names == {"results.md", "results.csv", "capabilities.md", "capabilities.csv", "episodes.json",
                     "success_by_mode.png", "trajectory.png", "success_by_mode.svg", "trajectory.svg"}
    assert all((out / n).is_file() for n in names)
    assert json.loads((out / "episodes.json").read_text()) == episodes
    cap = (out / "capabilities.md").read_text()
    assert "| relative-positioning | ✓ | ✓ |" in cap and "- tower-of-hanoi: matches the paper's Table 4.1" in cap
    assert "symbolic − direct" in (out / "results.md").read_text()
    chart = cv2.imread(str(out / "success_by_mode.png"))
    assert chart.shape[0] == 480 and chart.shape[1] >= 720 and chart.std() > 10  # drawn, not blank
    assert cv2.imread(str(out / "trajectory.png")).shape == (720, 1000, 3)
    svg = (out / "success_by_mode.svg").read_text()
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg and "tower-of-hanoi" in svg
    # written again over the old files: nothing refused
    write_tables(out, study)


def test_without_the_plotting_library_the_charts_are_left_out_and_said_so(tmp_path, monkeypatch):
    import sim.experiments.report as report

    monkeypatch.setattr(report, "plots_missing", lambda: "matplotlib is not installed (pip install -e '.[plots]')")
    log = io.StringIO()
    assert report.write_charts(tmp_path, study_of([ep()]), log) == []
    assert "left out success_by_mode and trajectory: matplotlib is not installed" in log.getvalue()
    assert not list(tmp_path.iterdir())


def test_bar_chart_grows_with_the_groups():
    from sim.experiments.charts import success_chart

    narrow = success_chart(summarise([ep("t0", m) for m in ("symbolic", "direct")]))
    wide = success_chart(summarise([ep(f"t{k}", m) for k in range(8) for m in ("symbolic", "direct")]))
    assert wide.get_figwidth() > narrow.get_figwidth()
    assert len(wide.axes[0].patches) == 16  # a bar per task and mode


def test_the_bar_chart_takes_every_rate_from_none_to_all():
    from sim.experiments.charts import success_chart

    # 6 of 6: the Wilson interval's upper end is 1 less a rounding error, which gave a negative error bar
    rows = summarise([ep("t0", m, seed=k, success=m == "symbolic") for m in ("symbolic", "direct") for k in range(6)])
    assert [r["success_rate"] for r in rows] == [1.0, 0.0]
    assert len(success_chart(rows).axes[0].patches) == 2


def test_the_trajectory_comes_from_an_episode_if_it_has_poses():
    pick, place, source = representative_pick_place([ep(success=False), ep(seed=4)])
    assert (pick.x, place.z, round(place.yaw_deg)) == (-0.2, 0.05, 90) and "seed 4" in source
    _, _, source = representative_pick_place([broken()])
    assert source == "a fixed example"


# ============================================================================ the command

def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "vsl", *args], capture_output=True, text=True, cwd=cwd)


def one_line_error(r):
    lines = [line for line in r.stderr.strip().splitlines() if not line.startswith(("b3", "pybullet build", "argv"))]
    assert r.returncode != 0
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("vsl: error: ") and "Traceback" not in r.stderr
    return lines[0]


def test_compare_rejects_an_unknown_task_or_variant_and_writes_nothing(tmp_path):
    out, js = tmp_path / "out", tmp_path / "s.json"
    line = one_line_error(run("compare", "roof-placement", "no-such-task", "--seeds", "1", "--out", str(out),
                              "--json", str(js)))
    assert "unknown task 'no-such-task'" in line
    line = one_line_error(run("compare", "roof-placement", "--variants", "standard,sideways", "--seeds", "1",
                              "--out", str(out), "--json", str(js)))
    assert "unknown variant 'sideways'" in line and "camera-moved" in line
    assert not out.exists() and not js.exists()


def test_compare_writes_its_folder(tmp_path):
    # the smallest real study: one task, one seed, both modes (about 20 s)
    r = run("compare", "roof-placement", "--seeds", "1", "--out", "tmp", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("| task | mode | variant |") and r.stdout.count("| roof-placement |") == 2
    out = tmp_path / "tmp"
    for name in ("results.md", "results.csv", "capabilities.md", "capabilities.csv", "episodes.json",
                 "episodes.jsonl", "study.json", "success_by_mode.png", "success_by_mode.svg", "trajectory.png",
                 "trajectory.svg", "roof-placement-before_after.png",
                 "roof-placement-match.png"):
        assert (out / name).is_file(), name
    assert (out / "roof-placement-steps.png").is_file()  # the first episode shown is a symbolic one
    assert len(json.loads((out / "episodes.json").read_text())) == 2
    assert "roof-placement: not in the paper's Table 4.1" in (out / "capabilities.md").read_text()


def test_the_colour_only_camera_gives_no_depth_in_the_demonstration_or_in_reproduction():
    from sim.experiments.episode import EpisodeConfig, _JudgedWorld, demonstrate
    from sim.taskfile import load_task
    from sim.world import SimWorld

    task = load_task("roof-placement")
    demo = demonstrate(task, EpisodeConfig(variant="colour-only"))
    assert all(s.depth is None and s.rgb.shape == (960, 1280, 3) for op in demo.operations for s in (op.pre, op.post))
    assert all(op.pre.depth is not None for op in demonstrate(task, EpisodeConfig()).operations)
    with SimWorld.create(task, with_robot=False) as world:
        world.lay_out_demonstration(__import__("numpy").random.default_rng(0))
        seen = _JudgedWorld(world, task, depth=False).observe()
        assert seen.depth is None and seen.rgb.any()


def test_a_report_without_pictures_keeps_the_studys_pictures_and_drops_other_tasks(tmp_path):
    from sim.experiments.report import write_report

    for name in ("tower-of-hanoi-steps.png", "domino-steps.png", "domino-match.png"):
        (tmp_path / name).write_bytes(b"x")
    write_report(tmp_path, study_of([ep(), ep(mode="direct")]), pictures=False, log=io.StringIO())
    assert (tmp_path / "tower-of-hanoi-steps.png").exists()
    assert not (tmp_path / "domino-steps.png").exists() and not (tmp_path / "domino-match.png").exists()
