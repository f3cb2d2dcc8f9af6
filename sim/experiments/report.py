"""The files of a study (``vsl compare --out DIR``): tables, the capability matrix, pictures.

:func:`write_report` writes into a folder

- ``results.md``, ``results.csv``: one row per task, mode and variant (episodes,
  successes, success rate with its 95 % Wilson interval, failed operations out of all,
  mean operations executed, mean planning and wall time), and in ``results.md`` symbolic
  minus direct success rate per task and variant, in percentage points;
- ``capabilities.md``, ``capabilities.csv``: Table 4.1 of the paper regenerated from the
  runs (:func:`capability_matrix`), with a line per task saying whether its column
  matches the paper's (:data:`paper_table_4_1`);
- ``episodes.json``: every episode dict;
- ``success_by_mode.png`` (:func:`success_chart`), ``trajectory.png``
  (:func:`trajectory_plot`, like Fig. 4.4) and, per task, ``TASK-before_after.png`` and
  ``TASK-match.png`` from one episode re-run in this process for its images
  (:func:`episode_pictures`, the pictures of ``vsl run --pictures``).

Pictures are drawn with OpenCV, RGB ``uint8``, with the text helpers of :mod:`vsl.pictures.drawing`.
"""

from __future__ import annotations

import csv
import io
import sys
from pathlib import Path
from typing import Iterable, Sequence, TextIO

from sim.experiments.records import EpisodeRecord, records
from sim.experiments.charts import plots_missing, representative_pick_place, save_figure, success_chart, trajectory_plot
from sim.experiments.kinds import failure_kind, family_table
from sim.experiments.pictures import PictureJob, picture_episode, run_picture_job, slug
from sim.experiments.summary import differences, format_table, pivot_table
from sim.taskspec import CAPABILITIES
from vsl.errors import VslError
from vsl.io import atomic_write_json, atomic_write_text, write_png

TICK, NONE, CROSS = "✓", "−", "✗"  # succeeded / not exercised / exercised, never succeeded

#: Table 4.1 of the paper: which capability each of its tasks shows (True: ticked).
paper_table_4_1: dict[str, dict[str, bool]] = {
    task: dict(zip(CAPABILITIES, ticks)) for task, ticks in {
        #                     relative absolute classification turn-taking user-intervention
        "animal-puzzle":       (True,  False, False, False, False),
        "alphabet-ordering":   (True,  True,  False, False, False),
        "tower-of-hanoi":      (True,  True,  False, True,  True),
        "animals-vs-machines": (False, False, True,  True,  True),
        "domino":              (True,  False, False, True,  True),
    }.items()}

CSV_COLUMNS = ("task", "mode", "planner", "variant", "episodes", "successes", "success_rate", "ci95_low", "ci95_high",
               "operations_failed", "believed_but_failed", "doubted_but_held", "operations_total", "mean_operations", "planning_s", "wall_s", "broken")


# ================================================================================ tables

def _in_order(values: Iterable) -> list:
    return list(dict.fromkeys(values))


def results_csv(rows: Sequence[dict]) -> str:
    """The summary rows as CSV, columns :data:`CSV_COLUMNS`."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in rows:
        w.writerow([r["task"], r["mode"], r.get("planner", ""), r["variant"], r["episodes"], r["successes"], f"{r['success_rate']:.4f}",
                    f"{r['ci95'][0]:.4f}", f"{r['ci95'][1]:.4f}", r["operations_failed"], r.get("believed_but_failed", 0),
                    r.get("doubted_but_held", 0), r["operations_total"],
                    f"{r['mean_operations']:.2f}", f"{r['planning_s']:.3f}", f"{r['wall_s']:.2f}",
                    r.get("broken", 0)])
    return buf.getvalue()


def comparison_table(rows: Sequence[dict]) -> str:
    """Symbolic minus direct success rate per task and variant (Markdown); empty without both modes."""
    diffs = differences(list(rows))
    if not diffs:
        return ""
    lines = ["| task | variant | symbolic | direct | symbolic − direct |", "|---|---|---|---|---|"]
    for d in diffs:
        variant = f"{d['variant']} ({d['planner']})" if d.get("planners_compared") else d["variant"]
        lines.append(f"| {d['task']} | {variant} | {100 * d['symbolic']:.0f} % | {100 * d['direct']:.0f} % | "
                     f"{d['difference_pp']:+.0f} pp |")
    return "\n".join(lines)


def _seeds(n: int) -> str:
    return "seed 0 (1 per task, mode and variant)" if n == 1 else f"seeds 0-{n - 1} ({n} per task, mode and variant)"


def results_markdown(study: dict) -> str:
    rows = study["summary"]
    episodes = study["episodes"]
    tasks = _in_order(e["task"] for e in episodes)
    parts = ["# vsl compare: results", "",
             f"Tasks: {', '.join(tasks)}; modes: {', '.join(study.get('modes') or _in_order(r['mode'] for r in rows))}; "
             f"variants: {', '.join(study.get('variants') or _in_order(r['variant'] for r in rows))}; "
             + _seeds(study["seeds"]) if study.get("seeds") else f"Tasks: {', '.join(tasks)}", "",
             "Success is the ground-truth end state; the interval is the 95 % Wilson score interval; "
             "failed ops counts the steps (operations) that failed on ground truth, out of all steps, in both "
             "modes alike; belief ≠ truth counts the steps the robot believed done that failed on ground truth, "
             "plus those it doubted that held.", "",
             format_table(rows), ""]
    pivot = pivot_table(rows)
    if pivot:
        parts += ["## Successes by variant and mode", "", pivot, ""]
    comparison = comparison_table(rows)
    if comparison:
        parts += ["## Symbolic against direct", "",
                  "Success rate of symbolic minus that of direct reproduction on the same seeds, "
                  "in percentage points.", "", comparison, ""]
    families = family_table(episodes)
    if families:
        parts += ["## Per family", "", "Tasks of one family (generated tasks: the name without its numbers) "
                  "counted together; failures named by kind (sim/experiments/kinds.py).", "", families, ""]
    failed = [e for e in episodes if not e.get("success")]
    if failed:
        parts += ["## Failed episodes by kind", ""]
        parts += [f"- {e['task']} {e['mode']} seed {e['seed']} ({e['variant']}): {failure_kind(e)}" for e in failed]
        parts.append("")
    broken = [e for e in records(episodes) if e.error is not None]
    if broken:
        parts += ["## Episodes that broke (counted as failures)", ""]
        parts += [f"- {e.task} {e.mode}{' ' + e.planner if e.planner else ''} seed {e.seed} "
                  f"({e.variant}): {e.error}" for e in broken]
        parts.append("")
    return "\n".join(parts)


def exercised(episode: EpisodeRecord, capabilities: dict[str, Sequence[str]] | None = None) -> list[str]:
    """The capabilities an episode exercised: its ``exercised`` list, else its task file's."""
    if episode.exercised is not None:
        return list(episode.exercised)
    caps = (capabilities or {}).get(episode.task)
    if caps is None:
        try:
            from sim.taskfile import load_task

            caps = load_task(episode.task).capabilities
        except VslError:
            caps = ()
    return list(caps)


def capability_matrix(episodes: Sequence[EpisodeRecord | dict], capabilities: dict[str, Sequence[str]] | None = None,
                      tasks: Sequence[str] | None = None) -> dict[str, dict[str, str]]:
    """Table 4.1 from runs: ``matrix[capability][task]`` is ✓ if an episode of the task that
    exercised the capability succeeded, ✗ if some exercised it and none succeeded, − if none
    exercised it. Rows are :data:`sim.taskspec.CAPABILITIES`; columns ``tasks`` (default: the
    episodes' tasks in order). ``capabilities`` (task name: the task file's list) stands in
    for episodes without an ``exercised`` list."""
    recs = records(episodes)
    tasks = list(tasks) if tasks is not None else _in_order(e.task for e in recs)
    matrix = {c: {t: NONE for t in tasks} for c in CAPABILITIES}
    for e in recs:
        if e.task not in tasks:
            continue
        for c in exercised(e, capabilities):
            if c not in matrix:
                continue
            if e.success:
                matrix[c][e.task] = TICK
            elif matrix[c][e.task] == NONE:
                matrix[c][e.task] = CROSS
    return matrix


def paper_column(task: str) -> dict[str, str] | None:
    col = paper_table_4_1.get(task)
    return None if col is None else {c: TICK if col[c] else NONE for c in CAPABILITIES}


def paper_lines(matrix: dict[str, dict[str, str]]) -> list[str]:
    """Per task of the matrix: whether its column matches the paper's Table 4.1."""
    tasks = list(next(iter(matrix.values()))) if matrix else []
    lines = []
    for t in tasks:
        paper = paper_column(t)
        if paper is None:
            lines.append(f"{t}: not in the paper's Table 4.1")
            continue
        diff = [f"{c} {matrix[c][t]} here, {paper[c]} in the paper" for c in CAPABILITIES if matrix[c][t] != paper[c]]
        lines.append(f"{t}: matches the paper's Table 4.1" if not diff
                     else f"{t}: differs from the paper's Table 4.1: " + "; ".join(diff))
    return lines


def capabilities_markdown(matrix: dict[str, dict[str, str]], n_episodes: dict[str, int] | None = None) -> str:
    tasks = list(next(iter(matrix.values()))) if matrix else []
    head = "| capability | " + " | ".join(tasks) + " |"
    lines = ["# Capabilities (Table 4.1 of the paper, regenerated from the runs)", "", head,
             "|" + "---|" * (len(tasks) + 1)]
    for c in CAPABILITIES:
        lines.append(f"| {c} | " + " | ".join(matrix[c][t] for t in tasks) + " |")
    lines += ["", f"{TICK}: at least one episode that exercised the capability on the task succeeded; "
              f"{CROSS}: episodes exercised it and none succeeded; {NONE}: no episode exercised it."]
    if n_episodes:
        lines.append("Episodes per task: " + ", ".join(f"{t} {n_episodes.get(t, 0)}" for t in tasks) + ".")
    lines += ["", "## Against the paper", ""] + [f"- {line}" for line in paper_lines(matrix)] + [""]
    return "\n".join(lines)


def capabilities_csv(matrix: dict[str, dict[str, str]]) -> str:
    tasks = list(next(iter(matrix.values()))) if matrix else []
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["capability", *tasks])
    for c in CAPABILITIES:
        w.writerow([c, *(matrix[c][t] for t in tasks)])
    return buf.getvalue()


# ============================================================================ the folder

def write_tables(out: Path, study: dict) -> list[Path]:
    """results.md/.csv, capabilities.md/.csv and episodes.json in ``out`` (created)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    episodes = study["episodes"]
    tasks = list(study.get("tasks") or _in_order(e["task"] for e in episodes))
    matrix = capability_matrix(episodes, study.get("tasks"), tasks)
    counts = {t: sum(e["task"] == t for e in episodes) for t in tasks}
    files = {"results.md": results_markdown(study), "results.csv": results_csv(study["summary"]),
             "capabilities.md": capabilities_markdown(matrix, counts), "capabilities.csv": capabilities_csv(matrix)}
    written = []
    for name, text in files.items():
        atomic_write_text(out / name, text)
        written.append(out / name)
    atomic_write_json(out / "episodes.json", episodes)
    written.append(out / "episodes.json")
    return written


def write_charts(out: Path, study: dict, log: TextIO | None = None) -> list[Path]:
    """success_by_mode.png/.svg and trajectory.png/.svg in ``out``; without the plotting library,
    none, and ``log`` says which were left out and why."""
    missing = plots_missing()
    if missing:
        print(f"charts: left out success_by_mode and trajectory: {missing}", file=log or sys.stderr, flush=True)
        return []
    out = Path(out)
    written = save_figure(success_chart(study["summary"]), out / "success_by_mode.png")
    pick, place, source = representative_pick_place(study["episodes"])
    return written + save_figure(trajectory_plot(pick, place, source=source), out / "trajectory.png")


def picture_jobs(study: dict) -> list[PictureJob]:
    """One picture re-run per task of the study: its first successful symbolic episode, else its first."""
    texts, sources = study.get("task_texts") or {}, study.get("task_sources") or {}
    jobs = []
    for task in _in_order(e["task"] for e in study["episodes"]):
        e = picture_episode(study["episodes"], task)
        jobs.append(PictureJob(task, sources.get(task, task), texts.get(task), e))
    return jobs


def write_episode_pictures(out: Path, study: dict, log: TextIO | None = None, backend=None) -> list[Path]:
    """Per task, TASK-before_after.png, TASK-steps.png and TASK-match.png of one episode,
    re-run as jobs on ``backend`` (default: in this process, one after the other)."""
    log = log if log is not None else sys.stderr
    out = Path(out)
    jobs = picture_jobs(study)
    written: list[Path] = []
    for job in jobs:
        e = job.episode
        print(f"pictures: re-running {job.task} {e.mode}{f' ({e.planner})' if e.planner else ''} seed {e.seed} "
              f"({e.variant})", file=log, flush=True)

    def on_done(k: int, result) -> None:
        if not isinstance(result, dict):  # a picture that cannot be made does not spoil the study's files
            print(f"pictures: {jobs[k].task}: {result}", file=log, flush=True)
            return
        for name, image in result.items():
            path = out / f"{slug(jobs[k].task)}-{name}"
            write_png(path, image)
            written.append(path)

    if backend is None:
        for k, job in enumerate(jobs):
            on_done(k, run_picture_job(job))
    else:
        backend.run(run_picture_job, jobs, on_done)
    return written


def write_report(out: Path, study: dict, pictures: bool = True, log: TextIO | None = None, backend=None) -> list[Path]:
    """Everything of the module docstring in ``out``; ``pictures=False`` leaves out the episode
    re-runs (tables and charts only). Returns the files written."""
    written = write_tables(out, study) + write_charts(out, study, log)
    if pictures:
        written += write_episode_pictures(out, study, log, backend)
    # an earlier study's pictures of other tasks would pass for this one's (without pictures made
    # now, those of this study's tasks stay: vsl report leaves vsl compare's pictures alone)
    ours = {slug(t) for t in _in_order(e["task"] for e in study["episodes"])}
    for pattern in ("*-before_after.png", "*-steps.png", "*-match.png"):
        for stale in set(Path(out).glob(pattern)) - set(written):
            if pictures or stale.name.rsplit("-", 1)[0] not in ours:
                stale.unlink()
    return written


__all__ = ["paper_table_4_1", "capability_matrix", "paper_lines", "results_csv", "results_markdown",
           "capabilities_markdown", "capabilities_csv", "comparison_table", "write_report", "write_tables", "write_charts", "write_episode_pictures",
           "picture_jobs"]
