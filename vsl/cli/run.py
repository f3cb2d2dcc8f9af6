"""``vsl run``: one episode in the simulator, judged on ground truth."""

from __future__ import annotations

import argparse
from pathlib import Path

from vsl.cli import checks as check
from vsl.cli import gate as paths
from vsl.cli.learning import _write_json
from vsl.cli.text import run_summary
from vsl.errors import UsageError


def cmd_run(args: argparse.Namespace) -> int:
    from sim.experiments.episode import EpisodeConfig, run_episode
    from sim.taskfile import load_task
    from vsl.perception.matching import MatchParams
    from vsl.settings import PlanningParams, Settings

    task = load_task(args.task)
    from sim.process import tune_for_episodes

    tune_for_episodes()
    from sim.experiments.study import knows_variant
    from symbolic.planning import PLANNERS

    if not knows_variant(task, args.variant):
        from sim.experiments.variants import get_variant

        get_variant(args.variant, task)  # the one line that names the known ones
    if args.planner not in PLANNERS:
        raise UsageError(f"unknown planner {args.planner!r} (known: {', '.join(PLANNERS)})")
    settings = Settings(match=MatchParams(matcher=args.matcher, adaptive=not args.fixed_frame),
                        planning=PlanningParams(planner=args.planner))
    config = EpisodeConfig(mode=args.mode, seed=args.seed, settings=settings, classify=args.classify,
                           variant=args.variant, problem_file=args.problem, out=args.out)
    episode = run_episode(task, config, progress=lambda d, n, what: check.progress(f"{task.name}: reproducing")(d, n))
    result = episode.to_dict()
    if args.json:
        _write_json(args.json, result, args)
    if args.pictures is not None:
        _run_pictures(args.pictures, episode)
    notes = []
    missing = next((st for st in episode.run.steps if st.missing is not None), None)
    if missing is not None:  # where a picture shows why, say where it is, or how to get it
        picture = f"step{missing.index:02d}_not_found.png"
        notes.append(f"  what step {missing.index} saw: {args.pictures / picture}" if args.pictures is not None
                     else f"  (--pictures DIR draws what step {missing.index} saw, as {picture})")
    print(run_summary(result, f"{task.name} {args.mode} seed {args.seed} ({args.variant})", tuple(notes)))
    return 0 if result["success"] else check.EXIT_NOT_ACHIEVED


def _run_pictures(folder: Path, episode) -> None:
    """Per step: the pick and place matches in what the robot saw, or why nothing matched."""
    from sim.experiments.pictures import episode_pictures
    from vsl.io import write_png

    for name, image in episode_pictures(episode).items():
        write_png(folder / name, image)
    print(f"pictures in {folder}/")


def register(sub) -> None:
    """Add this module's verbs to the parser's subcommands."""
    from sim.experiments.variants import VARIANTS

    p = check.verb(sub, "run", "demonstrate, learn, reproduce and score a task in the simulator")
    symbolic = {"mode": ("symbolic",)}
    p.add_argument("task", type=paths.task, help="built-in task name or path to a task file")
    p.add_argument("--mode", choices=["symbolic", "direct"], default="symbolic",
                   help="symbolic (plan with PDDL, default) or direct (replay the demonstration)")
    p.add_argument("--planner", default="fast-downward-opt", only=symbolic, help="planner for symbolic mode "
                   "(default fast-downward-opt, optimal plans; also fast-downward, pyperplan, pyperplan-opt, bfs)")
    p.add_argument("--problem", type=paths.pddl, only=symbolic, help="symbolic mode: execute this (edited) problem "
                   "file")
    p.add_argument("--out", type=paths.pddl_out, only=symbolic, help="symbolic mode: write domain.pddl and "
                   "problem.pddl here")
    p.add_argument("--seed", type=check.seed, default=0, help="random seed (default 0)")
    p.add_argument("--json", type=paths.json_out, help="write the episode result here")
    p.add_argument("--pictures", type=paths.pictures_out, help="write match overlays per step and a before/after "
                   "strip here")
    p.add_argument("--matcher", default="auto", help="matcher: sift, template or auto (default)")
    p.add_argument("--fixed-frame", action="store_true", help="turn the adaptive frame off")
    p.add_argument("--variant", default="standard",
                   help=f"perturbation of the reproduction: {', '.join(VARIANTS)}, or one the task file defines")
    p.add_argument("--classify", action="store_true", only={"mode": ("direct",)},
                   help="classification mode: pick the best-matching learned operation at each turn")
    p.set_defaults(func=cmd_run)
