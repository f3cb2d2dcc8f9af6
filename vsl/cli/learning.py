"""The verbs that list or draw tasks and record and learn a demonstration: ``vsl tasks``
(``--generate N``: task files nobody wrote, :mod:`sim.generator`), ``vsl demo``, ``vsl learn``."""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path
from typing import Any

from vsl.cli import checks as check
from vsl.cli import gate as paths
from vsl.errors import VslError

log = logging.getLogger("vsl.cli")


def cmd_tasks(args: argparse.Namespace) -> int:
    from sim.taskfile import catalogue

    if args.generate is not None:
        return _generate(args)
    cat = catalogue()
    width = max(len(n) for n in cat)
    for name, desc in cat.items():
        print(f"{name:<{width}}  {desc}")
    if args.json:
        _write_json(args.json, [{"name": n, "description": d} for n, d in cat.items()], args)
    return 0


def _knob(text: str) -> str:
    """A ``--set NAME=VALUE`` that names a knob and gives it a valid value (else a usage error)."""
    from sim.generator import Knobs, set_knob

    try:
        set_knob(Knobs(), text)
    except VslError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return text


def _families(text: str) -> list[str]:
    from sim.generator import FAMILIES

    names = [f.strip() for f in text.split(",") if f.strip()]
    unknown = [f for f in names if f not in FAMILIES]
    if not names or unknown:
        raise argparse.ArgumentTypeError(f"unknown family {(unknown or [text])[0]!r} (known: {', '.join(FAMILIES)})")
    return names


def _generate(args: argparse.Namespace) -> int:
    from sim.generator import generate

    if args.out is None:
        raise VslError("--generate N writes task files: give --out DIR")
    t0 = time.perf_counter()
    written = generate(args.generate, args.seed, args.out, args.families, args.set or [],
                       progress=check.progress(f"generating {args.generate} tasks"))
    draws = sum(g.attempts for g in written)
    per_family: dict[str, int] = {}
    for g in written:
        per_family[g.family] = per_family.get(g.family, 0) + 1
    print(f"wrote {len(written)} task files in {args.out}/ ({', '.join(f'{n} {f}' for f, n in per_family.items())}); "
          f"{draws} draws, {draws - len(written)} refused by their check; {time.perf_counter() - t0:.1f} s")
    if args.json:
        _write_json(args.json, [{"name": g.name, "family": g.family, "path": str(g.path), "attempts": g.attempts}
                                for g in written], args)
    return 0


def cmd_demo(args: argparse.Namespace) -> int:
    import numpy as np

    from sim.camera import CameraSpec
    from sim.experiments.episode import EpisodeConfig, demonstrate, resolve
    from sim.taskfile import load_task
    from vsl.learning.demonstration import save_demonstration

    task = load_task(args.task)
    from sim.process import tune_for_episodes

    tune_for_episodes()
    camera = CameraSpec()
    if args.resolution:
        camera = camera.with_resolution(*args.resolution)
    t0 = time.perf_counter()
    if args.video is not None:
        return _demo_film(task, camera, args, t0)
    # the demonstration `vsl run TASK --seed N` learns from, fiducials included
    demo = demonstrate(resolve(task, "standard")[0], EpisodeConfig(seed=args.seed, camera=camera),
                       progress=check.progress(f"{task.name}: recording"))
    out = save_demonstration(args.out, demo)
    res = demo.calibration.residuals_mm()
    print(f"wrote {out}/demo.json: {len(demo)} operations, {2 * len(demo)} images; "
          f"calibration from {len(res)} fiducial points, median residual {float(np.median(res)):.2f} mm; "
          f"{time.perf_counter() - t0:.1f} s")
    return 0


def _demo_film(task, camera, args: argparse.Namespace, t0: float) -> int:
    """``vsl demo TASK --video [NAME]``: the tutor filmed with its hand in view, the folder naming the film."""
    import numpy as np

    from sim.experiments.episode import resolve
    from sim.experiments.filming import write_film

    name = args.video
    if not name or Path(name).is_absolute() or ".." in Path(name).parts or "/" in name.rstrip("/"):
        raise VslError(f"--video {name!r}: a file name (tutor.mp4) or a folder name ending in / (frames/) "
                       "inside --out")
    label = f"{task.name}: filming"

    def progress(frames: int, _total: int) -> None:
        if sys.stderr.isatty() and not check.quiet():
            print(f"\r{label}: {frames} frames", end="", file=sys.stderr, flush=True)
    done = write_film(resolve(task, "standard")[0], camera, args.seed, args.out, name, progress=progress)
    if sys.stderr.isatty() and not check.quiet():
        print(file=sys.stderr)
    res = done["residuals_mm"]
    print(f"wrote {args.out}/demo.json naming {args.out / name}: {done['frames']} frames, {done['seconds']:.1f} s "
          f"at 10 frames a second; calibration from {len(res)} fiducial points, median residual "
          f"{float(np.median(res)):.2f} mm; {time.perf_counter() - t0:.1f} s (vsl learn {args.out} cuts it)")
    return 0


def _write_json(path: Path, data: Any, args: argparse.Namespace) -> None:
    check.write_json(path, data, args.stdout)


def _cut(folder: Path):
    """The demonstration in ``folder``, its recording cut into operations first where it names one
    that has not been cut (with a progress bar and a line per operation found)."""
    from vsl.learning.filmed import needs_cut, prepare_demonstration, recording_of

    recording = recording_of(folder) if needs_cut(folder) else None
    label = f"cutting {recording.path.name}" if recording is not None else ""
    demo, report = prepare_demonstration(folder, progress=check.progress(label) if label else None)
    if report is not None:
        print(f"cut {report.recording} ({report.frames} frames, {report.seconds:.1f} s) into "
              f"{len(report.operations)} operations in {report.cpu_seconds:.1f} s of CPU:")
        for k, op in enumerate(report.operations):
            print(f"  operation {k + 1}: {op['pre']} at {op['pre_time']:.1f} s (frame {op['pre_frame']}), "
                  f"{op['post']} at {op['post_time']:.1f} s (frame {op['post_frame']})")
        skipped = [s for s in report.spells if s["kind"] == "nothing"]
        if skipped:
            print("  no operation: the hand came and went, nothing changed, "
                  + ", ".join(f"{s['start']:.1f}-{s['end']:.1f} s" for s in skipped))
        for warning in report.warnings:
            log.warning("%s", warning)
    return demo


def summary_paths(demo: Path, json_out: Path | None, save: Path | None) -> tuple[Path, Path]:
    """Where ``vsl learn`` writes its summary and overlay pictures: beside ``--json`` (``OUT`` and
    ``OUT_overlays/``), else into the ``--save`` folder, else into the demonstration folder
    (``summary.json`` and ``overlays/``). Never ``learned.json``: that name is a saved model's."""
    if json_out is not None:
        return json_out, ((demo / "overlays") if json_out == check.STDOUT else
                          json_out.parent / f"{json_out.stem}_overlays")
    folder = save if save is not None else demo
    return folder / "summary.json", folder / "overlays"


def cmd_learn(args: argparse.Namespace) -> int:
    from vsl.io import write_png
    from vsl.learning.regions import LearningError
    from vsl.learning.task import learn

    out, pictures = summary_paths(args.demo, args.json, args.save)
    args.gate.output(out, paths.json_out, "--json")
    args.gate.output(pictures, paths.pictures_out, "the overlays' folder")
    demo = _cut(args.demo)
    try:
        learned = learn(demo)
    except LearningError as e:
        if e.pre is not None and e.post is not None and e.change is not None:
            from vsl.pictures.overlay import failure_overlay

            picture = pictures / f"op{e.operation:02d}_failure.png"
            write_png(picture, failure_overlay(e.pre, e.post, e.change, str(e)))
            raise LearningError(f"{e} (see {picture})", e.operation) from None
        raise
    for warning in learned.warnings:
        log.warning("%s: %s", args.demo, warning)
    _print_marker_fits(demo)
    from symbolic.instances import typing_report

    data = learned.to_dict()
    data["demonstration"] = str(args.demo)
    data["objects"] = typing_report(learned)
    if args.save is not None:  # first: the saved folder is written whole, then the summary and pictures into it
        learned.save(args.save)
        print(f"saved what was learned in {args.save}/ (vsl pddl {args.save} --world IMAGE reads it)")
    _write_json(out, data, args)
    for op in data["operations"]:
        pk, pl = op["pick"], op["place"]
        print(f"operation {op['operation']}: pick ({1000 * pk['x']:.1f}, {1000 * pk['y']:.1f}) mm "
              f"{pk['theta_deg']:.1f} deg -> place ({1000 * pl['x']:.1f}, {1000 * pl['y']:.1f}) mm "
              f"{pl['theta_deg']:.1f} deg, {op['object_feature_matches']} feature matches, {_thickness(op)}")
    for o in data["objects"]:
        print(f"{o['name']} ({o['type']}, operations {', '.join(map(str, o['operations']))}): {o['why']}")
    from vsl.pictures.overlay import operation_overlay, post_view

    for op in learned.operations:
        write_png(pictures / f"op{op.index:02d}.png", operation_overlay(op, post_view(learned, op)))
    per_op = [op.seconds for op in learned.operations]
    print(f"learned {len(per_op)} operations in {learned.seconds:.2f} s; wrote {out} and {pictures}/")
    return 0


def _thickness(op: dict) -> str:
    """How thick an operation's object was learned to be, how well that is known and what says so."""
    from vsl.learning.task import LearnParams
    from vsl.perception.heights import EVIDENCE

    t, sd = 1000 * op["thickness"], op.get("thickness_sd")
    why = EVIDENCE.get(str(op.get("thickness_from")), op.get("thickness_from"))
    if sd is None:
        return f"{t:.1f} mm thick ({why})"
    if op["thickness"] <= LearnParams().min_thickness:
        return f"flat (taken as {t:.1f} mm thick) +- {1000 * sd:.1f} mm ({why})"
    return f"{t:.1f} mm thick +- {1000 * sd:.1f} mm ({why})"


def _print_marker_fits(demo) -> None:
    """What the printed markers in each image gave, for a demonstration calibrated from them."""
    fits = getattr(demo.calibrator, "fits", None)
    if not fits:
        return
    import numpy as np

    last = {f.name: f for f in fits}  # an image calibrated twice (the first, at loading) counts once
    used = [len(f.used) for f in last.values()]
    worst = max(last.values(), key=lambda f: f.residual_mm)
    res = [f.residual_mm for f in last.values()]
    seen = f"{min(used)}" if min(used) == max(used) else f"{min(used)} to {max(used)}"
    print(f"calibrated each of {len(last)} images from the markers it shows ({seen} of {worst.of}): an image's "
          f"farthest marker corner lies {float(np.median(res)):.2f} mm from its fit (median of the images), "
          f"{worst.residual_mm:.2f} mm at most ({worst.name})")
    for f in last.values():
        if f.rejected:
            print(f"left out of {f.name}'s calibration, as disagreeing with the other markers: "
                  f"{', '.join(f'marker {i}' for i in f.rejected)}")


def register(sub) -> None:
    """Add this module's verbs to the parser's subcommands."""
    p = check.verb(sub, "tasks", "list the built-in tasks, or generate task files")
    p.add_argument("--json", type=paths.json_out, metavar="FILE", help="write the catalogue (or what was generated) "
                   "here (- for standard output)")
    p.add_argument("--generate", type=check.count, metavar="N", help="draw N task files, each checked in the "
                   "simulator (reach, overlap, the tutor's own success) before it is written")
    generating = {"generate": check.WITH}
    p.add_argument("--seed", type=check.seed, default=0, only=generating, help="--generate: random seed (default 0)")
    p.add_argument("--out", type=paths.task_files_out, metavar="DIR", only=generating, help="--generate: folder to "
                   "write the task files in")
    p.add_argument("--families", type=_families, metavar="F1,F2,...", only=generating, help="--generate: families to "
                   "draw in turn (default all: simple, shapes, small, twins, towers, slots, moved, mixed)")
    p.add_argument("--set", action="append", type=_knob, metavar="NAME=VALUE", only=generating, help="--generate: set "
                   "a knob of every family, "
                   "e.g. objects=3-5, shapes=box,hexagon, twins=0.5, towers=3 (repeatable; docs/generated-tasks.md)")
    p.set_defaults(func=cmd_tasks)
    p = check.verb(sub, "demo", "record a demonstration of a task in the simulator")
    p.add_argument("task", type=paths.task, help="built-in task name or path to a task file")
    p.add_argument("--out", required=True, type=paths.demonstration_out, help="demonstration folder to write")
    p.add_argument("--seed", type=check.seed, default=0, help="random seed (default 0)")
    p.add_argument("--resolution", type=check.resolution, help="camera resolution WxH (default 1280x960)")
    p.add_argument("--video", nargs="?", const="tutor.mp4", metavar="NAME",
                   help="film the tutor's hand at work at 10 frames a second instead of taking stills: into NAME "
                        "(default tutor.mp4, colour only; frames/ for numbered PNGs with their depth)")
    p.set_defaults(func=cmd_demo)
    p = check.verb(sub, "learn", "learn a demonstration folder (simulated or real photographs, or a film: "
                   "a recording demo.json names is cut into operations first)")
    p.add_argument("demo", type=paths.demonstration, help="demonstration folder with demo.json")
    p.add_argument("--json", type=paths.json_out, help="where to write a summary of what was learned (default: "
                   "summary.json in the --save folder, else in DEMO)")
    p.add_argument("--save", type=paths.learned_out, metavar="DIR",
                   help="save everything learned in DIR, for vsl pddl DIR without learning again")
    p.set_defaults(func=cmd_learn)
