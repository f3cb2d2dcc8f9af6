"""Symbolic against direct reproduction on the same seeds: the jobs of a study, running them
on a backend, and keeping every finished episode.

:func:`compare` runs every (task, mode, planner, seed, variant) episode on a backend
(:mod:`sim.experiments.backends`: local processes or Ray). With an ``out`` folder each
finished episode is appended at once to ``episodes.jsonl`` (:mod:`sim.experiments.journal`),
so that an interrupted study keeps what finished and ``resume=True`` runs only the rest.
:func:`study_from_folder` makes the study of a folder again, without running anything (what
``vsl report DIR`` reads). The numbers are in :mod:`sim.experiments.summary`, the files and
pictures in :mod:`sim.experiments.report`.
"""

from __future__ import annotations

import sys
import time
from contextlib import nullcontext
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Sequence, TextIO

from sim.experiments.backends import JobLost, PoolBackend, StudyInterrupted
from sim.experiments.episode import MODES, EpisodeConfig, run_episode
from sim.experiments.journal import (EPISODES, EpisodeLog, StudyLock, episode_key, merge_manifests, read_episodes,
                                     read_manifest, write_manifest)
from sim.experiments.summary import summarise
from sim.experiments.variants import VARIANTS
from sim.taskfile import parse_task, task_text
from sim.taskspec import TaskSpec
from vsl.errors import UsageError, VslError
from vsl.provenance import provenance
from vsl.settings import Settings


@dataclass(frozen=True)
class StudyTask:
    """A task of a study: what was given (a built-in task's name or a task file's path), the task
    file's text (what the workers get: no shared file system needed) and its specification."""

    source: str
    text: str
    spec: TaskSpec

    @property
    def name(self) -> str:
        return self.spec.name


@dataclass(frozen=True)
class Job:
    """One episode of a study, self-contained: it carries the task file's text and the settings."""

    task: str  # the task's name
    source: str  # a built-in task's name or a task file's path (for messages)
    text: str = field(repr=False)  # the task file's text
    mode: str = "direct"
    seed: int = 0
    variant: str = "standard"
    planner: str = ""  # symbolic mode: the planner; "" for direct replay
    settings: dict[str, Any] = field(default_factory=dict, repr=False, hash=False)

    @property
    def key(self) -> str:
        """What identifies the episode in ``episodes.jsonl`` (:func:`~sim.experiments.journal.episode_key`)."""
        return episode_key(self.text, self.mode, self.variant, self.seed, self.planner or None, self.settings)


def task_files(tasks: Sequence[str]) -> list[str]:
    """The tasks given, with each folder replaced by the task files (``*.toml``) in it, by name."""
    out: list[str] = []
    for t in tasks:
        folder = Path(t)
        if folder.is_dir():
            files = sorted(str(f) for f in folder.glob("*.toml") if f.is_file())
            if not files:
                raise VslError(f"{t}: no task file (*.toml) in this folder")
            out += files
        else:
            out.append(t)
    return list(dict.fromkeys(out))


def load_study_tasks(tasks: Sequence[str]) -> list[StudyTask]:
    """Each task given (built-in name, task file path, or a folder of task files) read once, its text kept."""
    out = []
    for t in task_files(tasks):
        text, where = task_text(t)
        out.append(StudyTask(t, text, parse_task(text, where)))
    return out


def run_job(job: Job) -> dict:
    """One episode in this process, as a dict (what ``vsl run --json`` writes, without what was
    learned), with the job's ``key`` and ``planner``. An episode that breaks is a failed
    episode, not a failed study."""
    try:
        spec = parse_task(job.text, job.source)
        settings = Settings.from_dict(job.settings) if job.settings else Settings()
        if job.planner:
            settings = settings.replace(planning=replace(settings.planning, planner=job.planner))
        config = EpisodeConfig(mode=job.mode, seed=job.seed, variant=job.variant, settings=settings)
        out = run_episode(spec, config).to_dict(with_learned=False)
    except Exception as e:
        out = broken(job, e)
    return {**out, "task": job.task, "key": job.key, "planner": job.planner}


def broken(job: Job, error: BaseException) -> dict:
    """The record of an episode that broke (or whose worker died)."""
    return {"task": job.task, "mode": job.mode, "seed": job.seed, "variant": job.variant, "planner": job.planner,
            "key": job.key, "success": False, "error": f"{type(error).__name__}: {error}", "operations": [],
            "timings": {}, "reproduction": {}}


def _format_seconds(s: float) -> str:
    s = int(round(s))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class ProgressBar:
    """A text bar on ``stream``: ``label [#####     ] 12/40  30 %  elapsed 1:02  ETA 2:25``.

    On a terminal it is redrawn in place (``\\r``) at every call; otherwise (a log, a pipe)
    a line is written each time another tenth of the jobs is done, and at the end.
    """

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 24,
                 clock: Callable[[], float] = time.monotonic, tty: bool | None = None):
        self.label, self.width, self.clock = label, width, clock
        self.stream = stream if stream is not None else sys.stderr
        self.tty = tty if tty is not None else bool(getattr(self.stream, "isatty", lambda: False)())
        self.start = clock()
        self.tenths = 0  # tenths already reported (not on a terminal)

    def line(self, done: int, total: int) -> str:
        elapsed = self.clock() - self.start
        frac = done / total if total else 1.0
        eta = _format_seconds(elapsed * (total - done) / done) if done else "?"
        bar = "#" * int(self.width * frac)
        return (f"{self.label} [{bar:<{self.width}}] {done}/{total} {100 * frac:3.0f} %  "
                f"elapsed {_format_seconds(elapsed)}  ETA {eta}")

    def __call__(self, done: int, total: int) -> None:
        if self.tty:
            end = "\n" if done >= total else ""
            print("\r" + self.line(done, total), end=end, file=self.stream, flush=True)
            return
        tenths = 10 * done // total if total else 10
        if tenths > self.tenths or done >= total:
            self.tenths = tenths
            print(self.line(done, total), file=self.stream, flush=True)


def knows_variant(spec: TaskSpec, name: str) -> bool:
    """Whether ``name`` is a variant of every task (:data:`sim.experiments.variants.VARIANTS`) or one the
    task file defines."""
    own = getattr(spec, "variant", None)  # task files may define variants of their own
    return name in VARIANTS or (own is not None and own(name) is not None)




def jobs_for(tasks: Sequence[StudyTask], seeds: int, variants: Sequence[str], modes: Sequence[str],
             planners: Sequence[str] = (), settings: Settings | None = None) -> list[Job]:
    """Every episode of a study, task by task, then variant, seed, mode and planner (so that the
    modes of one seed run side by side); a task runs only the variants it knows. Direct replay
    does not plan: it runs once whatever the planners."""
    settings = settings if settings is not None else Settings()
    planners = list(planners) or [settings.planning.planner]
    data = settings.to_dict()
    jobs = []
    for t in tasks:
        for variant in variants:
            if not knows_variant(t.spec, variant):
                continue
            for seed in range(seeds):
                for mode in modes:
                    for planner in (planners if mode == "symbolic" else [""]):
                        jobs.append(Job(t.name, t.source, t.text, mode, seed, variant, planner, data))
    return jobs


def check_study(tasks: Sequence[str], seeds: int, variants: Sequence[str], modes: Sequence[str],
                planners: Sequence[str] = ()) -> list[StudyTask]:
    """Fail early, before anything runs, on a bad task, variant, mode, planner or count; returns
    the study's tasks. A variant must be known to at least one of the tasks (a variant that a
    task file defines runs on that task only)."""
    if not tasks:
        raise UsageError("no task to compare (name one or more tasks, or --all)")
    if seeds < 1:
        raise UsageError(f"--seeds must be at least 1, got {seeds}")
    if not modes:
        raise UsageError("no mode to run (symbolic, direct)")
    for m in modes:
        if m not in MODES:
            raise UsageError(f"unknown mode {m!r} (known: {', '.join(MODES)})")
    if not variants:
        raise UsageError("no variant to run")
    if planners:
        from symbolic.planning import PLANNERS

        for p in planners:
            if p not in PLANNERS:
                raise UsageError(f"unknown planner {p!r} (known: {', '.join(PLANNERS)})")
    study_tasks = load_study_tasks(tasks)
    named: dict[str, str] = {}
    for t in study_tasks:
        if t.name in named:
            raise VslError(f"{t.source} and {named[t.name]} are both named {t.name!r}; a study tells tasks apart "
                           "by name (rename one)")
        named[t.name] = t.source
    for v in variants:
        if not any(knows_variant(t.spec, v) for t in study_tasks):
            own = [tv.name for t in study_tasks for tv in getattr(t.spec, "variants", ())]
            raise UsageError(f"unknown variant {v!r} (known: {', '.join(dict.fromkeys([*VARIANTS, *own]))})")
    return study_tasks


def check_out(out: Path | None, resume: bool) -> None:
    """A study folder that already holds episodes is carried on only when asked (``resume``)."""
    if out is not None and not resume and read_episodes(out):
        raise VslError(f"{out}/{EPISODES} already holds episodes of a study: add --resume to carry it on, "
                       "or give another --out")


def _manifest(tasks: Sequence[StudyTask], seeds: int, variants: Sequence[str], modes: Sequence[str],
              planners: Sequence[str], settings: Settings) -> dict:
    return {"tasks": {t.name: {"source": t.source, "text": t.text, "capabilities": list(t.spec.capabilities)}
                      for t in tasks},
            "seeds": seeds, "variants": list(variants), "modes": list(modes), "planners": list(planners),
            "settings": settings.to_dict(), "versions": provenance()}


def _study(manifest: dict, episodes: list[dict], wall_s: float) -> dict:
    tasks = manifest["tasks"]
    return {"summary": summarise(episodes), "episodes": episodes,
            "tasks": {name: list(t["capabilities"]) for name, t in tasks.items()},
            "task_sources": {name: t["source"] for name, t in tasks.items()},
            "task_texts": {name: t["text"] for name, t in tasks.items()},
            "seeds": manifest["seeds"], "variants": list(manifest["variants"]), "modes": list(manifest["modes"]),
            "planners": list(manifest.get("planners", [])), "wall_s": wall_s,
            "versions": manifest.get("versions"), "earlier_versions": manifest.get("earlier_versions", [])}


def order_episodes(episodes: list[dict], manifest: dict) -> list[dict]:
    """Episodes in the order of a study's jobs: task, variant, seed, mode, planner."""
    def rank(values: Sequence, value) -> int:
        values = list(values)
        return values.index(value) if value in values else len(values)

    return sorted(episodes, key=lambda e: (rank(manifest["tasks"], e["task"]), rank(manifest["variants"], e["variant"]),
                                           int(e.get("seed", 0)), rank(manifest["modes"], e["mode"]),
                                           rank(manifest.get("planners", []), e.get("planner", ""))))


def study_from_folder(folder: Path) -> dict:
    """The study of a folder that ``compare(out=...)`` wrote, from its manifest and every episode
    in its ``episodes.jsonl``, without running anything."""
    manifest = read_manifest(folder)
    episodes = order_episodes(read_episodes(folder), manifest)
    if not episodes:
        raise VslError(f"{folder}/{EPISODES}: no finished episode yet")
    return _study(manifest, episodes, sum((e.get("timings") or {}).get("wall_s", 0.0) for e in episodes))


def compare(task: str | Sequence[str], seeds: int, variants: Sequence[str] = ("standard",), workers: int = 0,
            progress: Callable[[int, int], None] | None = None, modes: Sequence[str] = MODES, *,
            planners: Sequence[str] = (), settings: Settings | None = None, backend=None,
            out: Path | None = None, resume: bool = False, log: TextIO | None = None) -> dict:
    """Run ``modes`` (symbolic with each of ``planners``, default the settings' planner) on seeds
    ``0 .. seeds-1`` and ``variants`` of one task or several, on ``backend`` (default: a pool of
    ``workers`` processes, 0: every usable core). With ``out``, each finished episode is
    appended to ``out/episodes.jsonl`` at once and ``resume`` skips those already there.

    Returns the summary rows, this study's episodes in job order, its tasks (name:
    capabilities; name: what was given; name: the task file's text), seeds, variants, modes,
    planners, wall time and how many episodes were resumed. Ctrl-C raises
    :class:`~sim.experiments.backends.StudyInterrupted`, whose message says what was kept."""
    t0 = time.perf_counter()
    settings = settings if settings is not None else Settings()
    tasks = [task] if isinstance(task, str) else list(dict.fromkeys(task))
    variants, modes = tuple(dict.fromkeys(variants)), tuple(dict.fromkeys(modes))
    planners = tuple(dict.fromkeys(planners)) or (settings.planning.planner,)
    study_tasks = check_study(tasks, seeds, variants, modes, planners)
    with StudyLock(out) if out is not None else nullcontext():  # one study at a time in a folder
        return _run_study(study_tasks, seeds, variants, modes, planners, settings, backend, workers, out, resume,
                          progress, log, t0)


def _run_study(study_tasks: list[StudyTask], seeds: int, variants: Sequence[str], modes: Sequence[str],
               planners: Sequence[str], settings: Settings, backend, workers: int, out: Path | None, resume: bool,
               progress: Callable[[int, int], None] | None, log: TextIO | None, t0: float) -> dict:
    check_out(out, resume)
    jobs = jobs_for(study_tasks, seeds, variants, modes, planners, settings)
    manifest = _manifest(study_tasks, seeds, variants, modes, planners, settings)
    done_before = {e["key"]: e for e in read_episodes(out)} if out is not None else {}
    todo = [j for j in jobs if j.key not in done_before]
    if out is not None:
        try:
            manifest = merge_manifests(read_manifest(out), manifest) if done_before else manifest
        except VslError:
            pass
        write_manifest(out, manifest)
    if resume and log is not None:
        print(f"resuming: {len(jobs) - len(todo)} of {len(jobs)} episodes already in {out}/{EPISODES}", file=log)
    finished: dict[str, dict] = {}
    journal = EpisodeLog(out) if out is not None else None

    def on_done(k: int, result: Any) -> None:
        job = todo[k]
        episode = broken(job, result) if isinstance(result, (JobLost, BaseException)) else result
        if journal is not None:
            journal.append(episode)
        finished[job.key] = episode
        if progress is not None:
            progress(len(finished), len(todo))

    backend = backend if backend is not None else PoolBackend(workers)

    def kept() -> str:
        return (f"{len(done_before) + len(finished)} of {len(jobs)} episodes are in {out}/{EPISODES}; "
                "the same command with --resume runs the rest") if out is not None else \
            f"{len(finished)} of {len(jobs)} episodes had finished (with --out they are kept)"

    try:
        backend.run(run_job, todo, on_done)
    except StudyInterrupted:
        raise StudyInterrupted(kept()) from None
    except VslError as e:  # the journal could not be written (a full disk): the study stops there
        raise VslError(f"{e}; {kept()}") from None
    finally:
        if journal is not None:
            journal.close()
    episodes = [finished.get(j.key) or done_before[j.key] for j in jobs]
    study = _study(_manifest(study_tasks, seeds, variants, modes, planners, settings), episodes,
                   time.perf_counter() - t0)
    study["resumed"] = len(jobs) - len(todo)
    return study


__all__ = ["Job", "StudyTask", "ProgressBar", "check_out", "check_study", "compare", "jobs_for", "knows_variant",
           "load_study_tasks", "order_episodes", "run_job", "study_from_folder"]
