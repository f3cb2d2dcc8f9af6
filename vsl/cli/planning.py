"""The verbs of the symbolic side: ``vsl pddl`` (domain and problem for a world image) and ``vsl plan``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vsl.cli import checks as check
from vsl.errors import VslError
from vsl.cli.learning import _write_json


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
    learned = _learned(args.demo)
    model = build_model(learned)
    # undistorted with the lens of the demonstration's camera (kept with what was learned, too)
    rgb, depth = read_world(args.demo, args.world, args.world_depth, learned.lens)
    texts = pddl_for_image(model, rgb, depth, name=args.world.name)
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


def register(sub) -> None:
    """Add this module's verbs to the parser's subcommands."""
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
