"""The ``vsl`` command line; the composition root, the only module that wires ``sim`` in.

Errors the user can cause print one line, ``vsl: error: ...``, and exit with status 1.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Sequence

from vsl.errors import VslError


def _resolution(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x960, got {text!r}") from None
    if not (64 <= w <= 4096 and 48 <= h <= 4096):
        raise argparse.ArgumentTypeError(f"resolution {w}x{h} is out of range (64..4096 x 48..4096)")
    return w, h


def _progress(label: str):
    def report(done: int, total: int) -> None:
        if sys.stderr.isatty() or done == total:
            bar = "#" * (20 * done // total)
            print(f"\r{label} [{bar:<20}] {done}/{total}", end="\n" if done == total else "",
                  file=sys.stderr, flush=True)
    return report


def cmd_tasks(args: argparse.Namespace) -> int:
    from sim.taskspec import catalogue

    cat = catalogue()
    width = max(len(n) for n in cat)
    for name, desc in cat.items():
        print(f"{name:<{width}}  {desc}")
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    import numpy as np

    from sim.taskspec import load_task
    from sim.camera import CameraSpec
    from sim.tutor import record_demonstration
    from sim.world import SimWorld
    from vsl.demonstration import save_demonstration

    task = load_task(args.task)
    camera = CameraSpec()
    if args.resolution:
        camera = camera.with_resolution(*args.resolution)
    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    with SimWorld.create(task, camera, with_robot=False) as world:
        world.lay_out_demonstration(rng)
        demo = record_demonstration(world.scene, task, progress=_progress(f"{task.name}: recording"))
    demo = type(demo)(demo.calibration, demo.operations, {**demo.source, "seed": args.seed})
    out = save_demonstration(args.out, demo)
    res = demo.calibration.residuals_mm()
    print(f"wrote {out}/demo.json: {len(demo)} operations, {2 * len(demo)} images; "
          f"calibration from {len(res)} fiducial points, median residual {float(np.median(res)):.2f} mm; "
          f"{time.perf_counter() - t0:.1f} s")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="vsl", description="Visuospatial Skill Learning: learn a tabletop "
                                     "task from one watched demonstration and reproduce it.")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("tasks", help="list the built-in tasks")
    p.set_defaults(func=cmd_tasks)

    p = sub.add_parser("demo", help="record a demonstration of a task in the simulator")
    p.add_argument("task", help="built-in task name or path to a task file")
    p.add_argument("--out", required=True, type=Path, help="demonstration folder to write")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--resolution", type=_resolution, help="camera resolution WxH (default 1280x960)")
    p.set_defaults(func=cmd_demo)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except VslError as e:
        print(f"vsl: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("vsl: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
