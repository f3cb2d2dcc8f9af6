"""The ``vsl`` command line; the composition root, the only module that wires ``sim`` in.

Errors the user can cause print one line, ``vsl: error: ...``, and exit with status 1; usage
errors exit with 2 and a task that ran but was not achieved with 3 (:mod:`vsl.cli.checks`).
Output paths are checked before any work starts.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

from vsl.cli import checks as check
from vsl.cli.text import run_summary
from vsl.errors import VslError


def cmd_tasks(args: argparse.Namespace) -> int:
    from sim.taskfile import catalogue

    check.output_file(args.json, "--json")
    cat = catalogue()
    width = max(len(n) for n in cat)
    for name, desc in cat.items():
        print(f"{name:<{width}}  {desc}")
    if args.json:
        _write_json(args.json, [{"name": n, "description": d} for n, d in cat.items()], args)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    import numpy as np

    from sim.camera import CameraSpec
    from sim.experiments.episode import EpisodeConfig, demonstrate, resolve
    from sim.taskfile import load_task
    from vsl.learning.demonstration import save_demonstration

    check.output_folder(args.out, "--out")
    task = load_task(args.task)
    camera = CameraSpec()
    if args.resolution:
        camera = camera.with_resolution(*args.resolution)
    t0 = time.perf_counter()
    # the demonstration `vsl run TASK --seed N` learns from, fiducials included
    demo = demonstrate(resolve(task, "standard")[0], EpisodeConfig(seed=args.seed, camera=camera),
                       progress=check.progress(f"{task.name}: recording"))
    out = save_demonstration(args.out, demo)
    res = demo.calibration.residuals_mm()
    print(f"wrote {out}/demo.json: {len(demo)} operations, {2 * len(demo)} images; "
          f"calibration from {len(res)} fiducial points, median residual {float(np.median(res)):.2f} mm; "
          f"{time.perf_counter() - t0:.1f} s")
    return 0


def _write_json(path: Path, data: dict, args: argparse.Namespace) -> None:
    check.write_json(path, data, args.stdout)


def cmd_learn(args: argparse.Namespace) -> int:
    from vsl.learning.demonstration import load_demonstration
    from vsl.io import write_png
    from vsl.learning.task import LearningError, learn

    out = args.json or (args.demo / "learned.json")
    check.output_file(out, "--json")
    check.output_folder(args.save, "--save")
    demo = load_demonstration(args.demo)
    pictures = (args.demo / "learned_overlays") if out == check.STDOUT else out.parent / f"{out.stem}_overlays"
    try:
        learned = learn(demo)
    except LearningError as e:
        if e.pre is not None and e.change is not None:
            from vsl.pictures.overlay import failure_overlay

            picture = pictures / f"op{e.operation:02d}_failure.png"
            write_png(picture, failure_overlay(e.pre, e.post, e.change, str(e)))
            raise LearningError(f"{e} (see {picture})", e.operation) from None
        raise
    from vsl.pictures.overlay import operation_overlay, post_view

    for op in learned.operations:
        write_png(pictures / f"op{op.index:02d}.png", operation_overlay(op, post_view(learned, op)))
    for warning in learned.warnings:
        print(f"vsl: warning: {args.demo}: {warning}", file=sys.stderr)
    from symbolic.instances import typing_report

    data = learned.to_dict()
    data["demonstration"] = str(args.demo)
    data["objects"] = typing_report(learned)
    _write_json(out, data, args)
    if args.save is not None:
        learned.save(args.save)
        print(f"saved what was learned in {args.save}/ (vsl pddl {args.save} --world IMAGE reads it)")
    for op in data["operations"]:
        pk, pl = op["pick"], op["place"]
        print(f"operation {op['operation']}: pick ({1000 * pk['x']:.1f}, {1000 * pk['y']:.1f}) mm "
              f"{pk['theta_deg']:.1f} deg -> place ({1000 * pl['x']:.1f}, {1000 * pl['y']:.1f}) mm "
              f"{pl['theta_deg']:.1f} deg, {op['object_feature_matches']} feature matches")
    for o in data["objects"]:
        print(f"{o['name']} ({o['type']}, operations {', '.join(map(str, o['operations']))}): {o['why']}")
    per_op = [op.seconds for op in learned.operations]
    print(f"learned {len(per_op)} operations in {learned.seconds:.2f} s; wrote {out} and {pictures}/")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from sim.experiments.episode import EpisodeConfig, run_episode
    from sim.taskfile import load_task
    from vsl.perception.matching import MatchParams
    from vsl.settings import PlanningParams, Settings

    check.output_file(args.json, "--json")
    check.output_folder(args.out, "--out", ("domain.pddl", "problem.pddl"))
    check.output_folder(args.pictures, "--pictures")
    task = load_task(args.task)
    settings = Settings(match=MatchParams(matcher=args.matcher, adaptive=not args.fixed_frame),
                        planning=PlanningParams(planner=args.planner))
    config = EpisodeConfig(mode=args.mode, seed=args.seed, settings=settings, classify=args.classify,
                           variant=args.variant, problem_file=args.problem, out=args.out)
    episode = run_episode(task, config, progress=lambda d, n, what: check.progress(f"{task.name}: reproducing")(d, n))
    result = episode.to_dict()
    steps = episode.run.steps
    missing = next((st for st in steps if st.missing is not None), None)
    if args.json:
        _write_json(args.json, result, args)
    folder = args.pictures or Path(f"vsl-pictures-{task.name}-seed{args.seed}")
    if args.pictures or missing is not None:
        _run_pictures(folder, episode)
    if missing is not None:
        raise VslError(f"{missing.reason} (see {folder / f'step{missing.index:02d}_not_found.png'})")
    print(run_summary(result, f"{task.name} {args.mode} seed {args.seed} ({args.variant})"))
    return 0 if result["success"] else check.EXIT_NOT_ACHIEVED


def _run_pictures(folder: Path, episode) -> None:
    """Per step: the pick and place matches in what the robot saw, or why nothing matched."""
    from sim.experiments.pictures import episode_pictures
    from vsl.io import write_png

    for name, image in episode_pictures(episode).items():
        write_png(folder / name, image)
    print(f"pictures in {folder}/")


def _learned(folder: Path):
    """A saved learned task (``learned.json`` of format vsl-learned/2), or a demonstration folder learned now."""
    from vsl.learning.saved import MANIFEST as LEARNED
    from vsl.learning.task import LearnedTask

    if (folder / LEARNED).is_file() and not (folder / "demo.json").is_file():
        return LearnedTask.load(folder)
    import vsl

    return vsl.learn_folder(folder)


def cmd_pddl(args: argparse.Namespace) -> int:
    from symbolic import build_model, pddl_for_image
    from symbolic.scene_graph import draw_scene_graph, placement_order, scene_graph
    from vsl.io import write_png
    from vsl.camera.lens import read_world

    check.output_folder(args.out, "--out", ("domain.pddl", "problem.pddl", "scene_graph.png"))
    check.output_file(args.json, "--json")
    model = build_model(_learned(args.demo))
    rgb, depth = read_world(args.demo, args.world, args.world_depth)  # undistorted with the demonstration's lens
    texts = pddl_for_image(model, rgb, depth)
    domain_path, problem_path = texts.write(args.out)
    seen = texts.perceived
    graph = scene_graph(seen.things, seen.atoms, tuple(k.name for k in model.kinds))
    write_png(args.out / "scene_graph.png", draw_scene_graph(graph, seen.view, "perceived scene"))
    problem = texts.problem_record
    print("placement order: " + ", ".join(n for n in placement_order(graph) if n != "table"))
    print(f"wrote {domain_path} ({len(model.domain.schemas)} action schemas, {len(model.domain.types)} types) and "
          f"{problem_path} ({len(problem.objects)} objects, {len(problem.init)} facts, {len(problem.goal)} goal facts)")
    if seen.missing:
        print(f"not seen in the world: {', '.join(seen.missing)}")
    if seen.inferred:
        print(f"inferred (hidden under others): {', '.join(seen.inferred)}")
    if args.json:
        _write_json(args.json, {"domain": str(domain_path), "problem": str(problem_path), "missing": list(seen.missing),
                                "inferred": list(seen.inferred), "init": sorted(" ".join(a) for a in problem.init),
                                "goal": sorted(" ".join(a) for a in problem.goal)}, args)
    return 0


def cmd_plan(args: argparse.Namespace) -> int:
    from symbolic.planning import PlanStatus, plan

    check.output_file(args.json, "--json")
    check.output_file(args.out, "--out")
    for path in (args.domain, args.problem):
        if not path.is_file():
            raise VslError(f"{path}: no such PDDL file")
    result = plan((args.domain, args.problem), args.planner, args.timeout)
    if result.status is not PlanStatus.SOLVED:
        raise VslError(result.message)
    for label in result.labels:
        print(label)
    if args.out is not None:  # the plan-file format other tools (VAL among them) read
        from vsl.io import atomic_write_text

        atomic_write_text(args.out, "".join(f"{label}\n" for label in result.labels) + f"; cost = {result.length}"
                          " (unit cost)\n")
    if args.json:
        _write_json(args.json, {"planner": result.planner, "length": result.length, "seconds": result.seconds,
                                "actions": list(result.labels), "message": result.message}, args)
    print(f";; {result.message}; {result.seconds:.2f} s", file=sys.stderr)
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    import sim.experiments.bench as bench

    check.output_file(args.json, "--json")
    t0 = time.perf_counter()
    if args.what == "perception":
        result = bench.perception(seeds=args.seeds, variant=args.variant, mode=args.mode)
    elif args.what == "episode":  # one Hanoi episode per mode, each in a fresh process: where the time goes
        result = bench.episode(seed=args.seed, repeats=args.repeats, against=args.against,
                               warm=args.warm)
    else:
        result = bench.arm(trials=args.trials, seed=args.seed)
    print(f"bench {args.what}: {time.perf_counter() - t0:.0f} s of wall time")
    if args.json:
        _write_json(args.json, result, args)
    return 0


def build_parser() -> argparse.ArgumentParser:
    import vsl

    parser = check.Parser(prog="vsl", description="Visuospatial Skill Learning: learn a tabletop "
                          "task from one watched demonstration and reproduce it.")
    parser.add_argument("--version", action="version", version=f"vsl {vsl.__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = check.verb(sub, "tasks", "list the built-in tasks")
    p.add_argument("--json", type=Path, metavar="FILE", help="write the catalogue here (- for standard output)")
    p.set_defaults(func=cmd_tasks)

    p = check.verb(sub, "demo", "record a demonstration of a task in the simulator")
    p.add_argument("task", help="built-in task name or path to a task file")
    p.add_argument("--out", required=True, type=Path, help="demonstration folder to write")
    p.add_argument("--seed", type=check.seed, default=0, help="random seed (default 0)")
    p.add_argument("--resolution", type=check.resolution, help="camera resolution WxH (default 1280x960)")
    p.set_defaults(func=cmd_demo)

    p = check.verb(sub, "learn", "learn a demonstration folder (simulated or real photographs)")
    p.add_argument("demo", type=Path, help="demonstration folder with demo.json")
    p.add_argument("--json", type=Path, help="where to write a summary of what was learned (default DEMO/learned.json)")
    p.add_argument("--save", type=Path, metavar="DIR",
                   help="save everything learned in DIR, for vsl pddl DIR without learning again")
    p.set_defaults(func=cmd_learn)

    _experiment_verbs(sub)
    return parser


def _experiment_verbs(sub) -> None:
    """The verbs that reproduce, plan and compare."""
    from sim.experiments.variants import VARIANTS

    p = check.verb(sub, "run", "demonstrate, learn, reproduce and score a task in the simulator")
    p.add_argument("task", help="built-in task name or path to a task file")
    p.add_argument("--mode", choices=["symbolic", "direct"], default="symbolic",
                   help="symbolic (plan with PDDL, default) or direct (replay the demonstration)")
    p.add_argument("--planner", default="fast-downward-opt", help="planner for symbolic mode (default "
                   "fast-downward-opt, optimal plans; also fast-downward, pyperplan, pyperplan-opt, bfs)")
    p.add_argument("--problem", type=Path, help="symbolic mode: execute this (edited) problem file")
    p.add_argument("--out", type=Path, help="symbolic mode: write domain.pddl and problem.pddl here")
    p.add_argument("--seed", type=check.seed, default=0, help="random seed (default 0)")
    p.add_argument("--json", type=Path, help="write the episode result here")
    p.add_argument("--pictures", type=Path, help="write match overlays per step and a before/after strip here")
    p.add_argument("--matcher", default="auto", help="matcher: sift, template or auto (default)")
    p.add_argument("--fixed-frame", action="store_true", help="turn the adaptive frame off")
    p.add_argument("--variant", default="standard",
                   help=f"perturbation of the reproduction: {', '.join(VARIANTS)}, or one the task file defines")
    p.add_argument("--classify", action="store_true",
                   help="classification mode: pick the best-matching learned operation at each turn")
    p.set_defaults(func=cmd_run)

    p = check.verb(sub, "pddl", "write domain.pddl and problem.pddl for a demonstration and a world image")
    p.add_argument("demo", type=Path, help="demonstration folder, or a learned task saved by vsl learn --save")
    p.add_argument("--world", type=Path, required=True, help="image of the world to plan in (RGB PNG)")
    p.add_argument("--world-depth", type=Path, help="its depth, 16-bit PNG in millimetres (optional)")
    p.add_argument("--out", type=Path, default=Path("."), help="folder for the two files (default: here)")
    p.add_argument("--json", type=Path, metavar="FILE", help="write what was perceived here (- for standard output)")
    p.set_defaults(func=cmd_pddl)

    p = check.verb(sub, "plan", "plan for a PDDL domain and problem and validate the plan")
    p.add_argument("domain", type=Path)
    p.add_argument("problem", type=Path)
    p.add_argument("--planner", default="fast-downward",
                   help="fast-downward (default), fast-downward-opt, pyperplan, pyperplan-opt or bfs")
    p.add_argument("--timeout", type=check.seconds, default=10.0, help="seconds (default 10)")
    p.add_argument("--json", type=Path, metavar="FILE", help="write the plan here (- for standard output)")
    p.add_argument("--out", type=Path, metavar="FILE", help="write the plan as a plan file: an action a line, then "
                   "'; cost = N'")
    p.set_defaults(func=cmd_plan)

    from sim.experiments.study_cli import add_study_verbs

    add_study_verbs(sub)

    p = check.verb(sub, "bench", "rerunnable benchmarks: the arm, or perception speed")
    p.add_argument("what", choices=["arm", "perception", "episode"])
    p.add_argument("--trials", type=check.count, default=50, help="arm: pick-and-place trials (default 50)")
    p.add_argument("--seeds", type=check.count, default=5, help="perception: seeds per task and world size (default 5)")
    p.add_argument("--seed", type=check.seed, default=0, help="arm: random seed; episode: the episode's (default 0)")
    p.add_argument("--variant", default="standard", help="perception: the variant of every episode (default "
                   "standard; colour-only: no depth)")
    p.add_argument("--mode", choices=["direct", "symbolic"], default="direct",
                   help="perception: the reproductions' mode (default direct)")
    p.add_argument("--against", type=Path, help="episode: another checkout of the code (e.g. a git worktree of an "
                   "earlier version), each episode run on it right before this one, for a side-by-side ratio")
    p.add_argument("--repeats", type=check.count, default=1, help="episode: episodes per mode (and code) (default 1)")
    p.add_argument("--warm", action="store_true", help="episode: time each episode after an untimed one in the same "
                   "process, as a study's worker runs its later episodes (what a process builds once left out)")
    p.add_argument("--json", type=Path, help="write the measurements here")
    p.set_defaults(func=cmd_bench)


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.stdout = sys.stdout
    args.argv = list(argv) if argv is not None else sys.argv[1:]
    try:
        if getattr(args, "json", None) == check.STDOUT:  # standard output is the JSON's alone
            from contextlib import redirect_stdout

            with redirect_stdout(sys.stderr):
                return int(args.func(args) or 0)
        return int(args.func(args) or 0)
    except VslError as e:
        print(f"vsl: error: {e}", file=sys.stderr)
        return check.EXIT_ERROR
    except KeyboardInterrupt:
        print("vsl: interrupted", file=sys.stderr)
        return check.EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
