"""The verbs of the symbolic side: ``vsl pddl`` (domain and problem for a world image) and ``vsl plan``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vsl.cli import checks as check
from vsl.cli import gate as paths
from vsl.cli.learning import _write_json
from vsl.errors import VslError


def _learned(folder: Path):
    """A saved learned task (``learned.json`` of format vsl-learned/2), or a demonstration folder learned now."""
    from vsl.learning.saved import MANIFEST as LEARNED
    from vsl.learning.task import LearnedTask

    if (folder / LEARNED).is_file() and not (folder / "demo.json").is_file():
        return LearnedTask.load(folder)
    import vsl

    return vsl.learn_folder(folder)


def _task_name(folder: Path) -> str:
    """What the task is called: the task its demonstration names (``source.task`` in ``demo.json``),
    else the folder's name."""
    from vsl.paths import read_json

    try:
        named = read_json(folder / "demo.json", "demonstration manifest").get("source", {}).get("task")
    except (VslError, AttributeError):
        named = None
    return named if isinstance(named, str) and named.strip() else folder.resolve().name


def cmd_pddl(args: argparse.Namespace) -> int:
    from symbolic import build_model, pddl_for_image
    from symbolic.model import domain_for
    from symbolic.scene_graph import draw_scene_graph, placement_order, scene_graph
    from vsl.camera.lens import read_world
    from vsl.io import write_png

    learned = _learned(args.demo)
    model = build_model(learned, name=_task_name(args.demo))
    # undistorted with the lens of the demonstration's camera (kept with what was learned, too)
    rgb, depth = read_world(args.demo, args.world, args.world_depth, learned.lens)
    texts = pddl_for_image(model, rgb, depth, name=args.world.name)
    domain_path, problem_path = texts.write(args.out)
    seen = texts.perceived
    graph = scene_graph(seen.things, seen.atoms, tuple(k.name for k in model.kinds))
    write_png(args.out / "scene_graph.png", draw_scene_graph(graph, seen.view, "perceived scene"))
    problem = texts.problem_record
    domain = domain_for(model.domain, problem)
    print("placement order: " + ", ".join(n for n in placement_order(graph) if n != "table"))
    print(f"wrote {domain_path} ({len(domain.schemas)} action schemas, {len(domain.types)} types) and "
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

    result = plan((args.domain, args.problem), args.planner, args.timeout, unified_planning=args.unified_planning)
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


def register(sub) -> None:
    """Add this module's verbs to the parser's subcommands."""
    p = check.verb(sub, "pddl", "write domain.pddl and problem.pddl for a demonstration and a world image")
    p.add_argument("demo", type=paths.demonstration_or_learned, help="demonstration folder, or a learned task saved "
                   "by vsl learn --save")
    p.add_argument("--world", type=paths.image, required=True, help="image of the world to plan in (RGB PNG)")
    p.add_argument("--world-depth", type=paths.depth, help="its depth, 16-bit PNG in millimetres (optional)")
    p.add_argument("--out", type=paths.pddl_out, default=Path("."), help="folder for the two files (default: here)")
    p.add_argument("--json", type=paths.json_out, metavar="FILE", help="write what was perceived here (- for "
                   "standard output)")
    p.set_defaults(func=cmd_pddl)
    p = check.verb(sub, "plan", "plan for a PDDL domain and problem and check the plan on the files as read")
    p.add_argument("domain", type=paths.pddl)
    p.add_argument("problem", type=paths.pddl)
    p.add_argument("--planner", default="fast-downward",
                   help="fast-downward (default), fast-downward-opt, pyperplan, pyperplan-opt or bfs")
    p.add_argument("--timeout", type=check.seconds, default=10.0,
                   help="seconds for the whole call, reading and checking included (default 10)")
    p.add_argument("--unified-planning", action="store_true",
                   help="check the plan with unified-planning's validator too (its start-up takes a second or more)")
    p.add_argument("--json", type=paths.json_out, metavar="FILE", help="write the plan here (- for standard output)")
    p.add_argument("--out", type=paths.plan_out, metavar="FILE", help="write the plan as a plan file: an action a line, then "
                   "'; cost = N'")
    p.set_defaults(func=cmd_plan)
