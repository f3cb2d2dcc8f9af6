"""The study's verbs of the command line: ``vsl compare`` (run a study) and ``vsl report``
(the tables, charts and pictures of a study folder, without running it again)."""

from __future__ import annotations

import argparse
import shlex
import sys

from vsl.cli import checks as check
from vsl.cli import gate as paths
from vsl.errors import VslError


def _names(text: str) -> list[str]:
    return list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))


def register(sub) -> None:
    from sim.experiments.backends import BACKENDS

    p = check.verb(sub, "compare", "run symbolic and direct reproduction on the same seeds and compare")
    p.add_argument("tasks", nargs="*", metavar="TASK", type=paths.tasks, help="built-in task names, task files, "
                   "or folders of task files (each *.toml in it; vsl tasks --generate writes one)")
    p.add_argument("--all", action="store_true", help="every built-in task")
    p.add_argument("--seeds", type=check.count, default=5, help="seeds 0..N-1 per task, mode and variant (default 5)")
    p.add_argument("--variants", default="standard", metavar="V1,V2,...",
                   help="comma-separated variants (default standard; see vsl run --variant)")
    p.add_argument("--modes", default="symbolic,direct", metavar="M1,M2",
                   help="comma-separated modes (default symbolic,direct)")
    p.add_argument("--planner", default="fast-downward-opt", metavar="P1,P2,...",
                   help="comma-separated planners for symbolic mode, each a column of the study "
                   "(default fast-downward-opt)")
    p.add_argument("--workers", type=check.workers, default=0,
                   help="parallel episodes (default: the cores this process may use; on a Ray cluster, its CPUs)")
    p.add_argument("--backend", choices=BACKENDS, default="pool",
                   help="where episodes run: local worker processes (default) or Ray tasks")
    p.add_argument("--address", metavar="ADDR", only={"backend": ("ray",)}, help="--backend ray: an existing Ray cluster (auto, or "
                   "ray://HOST:10001); without it a local Ray is started for the run")
    p.add_argument("--out", type=paths.study_out, metavar="DIR",
                   help="keep every finished episode in DIR/episodes.jsonl and write the study's tables and pictures")
    p.add_argument("--resume", action="store_true", help="carry on the study in --out DIR: run only the episodes "
                   "not in its episodes.jsonl yet")
    p.add_argument("--no-pictures", action="store_true", help="leave out the pictures' episode re-runs")
    p.add_argument("--json", type=paths.json_out, metavar="FILE", help="write the summary and every episode here")
    p.set_defaults(func=cmd_compare)

    p = check.verb(sub, "report", "write a study folder's tables, charts and pictures from its episodes")
    p.add_argument("folder", type=paths.study, metavar="DIR", help="a study folder written by vsl compare --out")
    p.add_argument("--pictures", action="store_true", help="also re-run one episode per task for its pictures "
                   "(TASK-before_after.png, TASK-steps.png, TASK-match.png)")
    p.add_argument("--json", type=paths.json_out, metavar="FILE", help="write the summary and every episode here")
    p.add_argument("--doc", type=paths.page_out, metavar="FILE", help="also write the results as one documentation "
                   "page (how the study was run, on which versions, and every table), e.g. docs/results.md")
    p.set_defaults(func=cmd_report)


def _resume_command(argv: list[str]) -> str:
    args = [a for a in argv if a != "--resume"]
    return shlex.join(["vsl", *args, "--resume"])


def cmd_compare(args: argparse.Namespace) -> int:
    from contextlib import nullcontext

    from sim.experiments.journal import StudyLock
    from sim.experiments.study import check_study
    from sim.taskfile import catalogue

    if args.all and args.tasks:
        raise VslError("name tasks or give --all, not both")
    if args.resume and args.out is None:
        raise VslError("--resume carries on the study in --out DIR: give --out")
    tasks = list(catalogue()) if args.all else list(dict.fromkeys(args.tasks))
    variants, modes, planners = _names(args.variants), _names(args.modes), _names(args.planner)
    study_tasks = check_study(tasks, args.seeds, variants, modes, planners)  # every complaint before any work
    with StudyLock(args.out) if args.out is not None else nullcontext():  # one study at a time in a folder,
        return _compare(args, tasks, study_tasks, variants, modes, planners)  # held until its report is written


def _compare(args: argparse.Namespace, tasks: list[str], study_tasks: list, variants: list[str], modes: list[str],
             planners: list[str]) -> int:
    from sim.experiments.backends import StudyInterrupted, make_backend
    from sim.experiments.study import ProgressBar, check_out, compare, jobs_for

    check_out(args.out, args.resume)
    backend = make_backend(args.backend, args.workers, args.address)
    n = len(jobs_for(study_tasks, args.seeds, variants, modes, planners))
    label = tasks[0] if len(study_tasks) == 1 else f"{len(study_tasks)} tasks"
    shown = ", ".join(tasks) if len(tasks) <= 8 else f"{', '.join(tasks[:3])}, ... ({len(tasks)} given)"
    shown += f": {len(study_tasks)} tasks" if len(study_tasks) != len(tasks) or len(tasks) > 8 else ""
    seeds = f"{args.seeds} seed" + ("s" if args.seeds != 1 else "")
    print(f"vsl compare: {n} episodes ({shown}; {', '.join(modes)}; {', '.join(variants)}; "
          f"{', '.join(planners)}; {seeds}) on {backend.describe()}", file=sys.stderr, flush=True)
    try:
        study = compare(tasks, args.seeds, variants=variants, modes=modes, planners=planners, backend=backend,
                        out=args.out, resume=args.resume, progress=None if check.quiet() else ProgressBar(f"{label}: episodes"), log=sys.stderr)
    except StudyInterrupted as e:
        from vsl.cli.main import terminated

        print(f"vsl: {'terminated' if terminated() else 'interrupted'}: {e}", file=sys.stderr)
        if args.out is not None:
            print(f"vsl: to carry on: {_resume_command(args.argv)}", file=sys.stderr)
        return check.EXIT_INTERRUPTED
    return _report(args, study, backend)


def _report(args: argparse.Namespace, study: dict, backend=None) -> int:
    from sim.experiments.kinds import family_table
    from sim.experiments.summary import format_table

    print(format_table(study["summary"]))
    families = family_table(study["episodes"])
    if families:
        print("\n" + families)
    if args.json:
        check.write_json(args.json, study, args.stdout)
    folder = getattr(args, "out", None) or getattr(args, "folder", None)
    if folder is not None:
        from sim.experiments.report import write_report

        pictures = args.pictures if hasattr(args, "pictures") else not args.no_pictures
        written = write_report(folder, study, pictures=pictures, log=sys.stderr, backend=backend)
        print(f"wrote {len(written)} files in {folder}/", file=sys.stderr)
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from sim.experiments.study import study_from_folder

    study = study_from_folder(args.folder)
    if args.doc is not None:
        from sim.experiments.results_page import results_page
        from vsl.io import atomic_write_text

        atomic_write_text(args.doc, results_page(study, str(args.folder)))
        print(f"wrote {args.doc}", file=sys.stderr)
    print(f"vsl report: {len(study['episodes'])} episodes in {args.folder}/episodes.jsonl", file=sys.stderr)
    return _report(args, study)


__all__ = ["cmd_compare", "cmd_report", "register"]
