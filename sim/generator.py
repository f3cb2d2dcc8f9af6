"""Tasks nobody wrote: task files drawn at random from a few families, each checked in the
simulator before it is written (``vsl tasks --generate N --seed S --out DIR``).

A generated task is an ordinary task file (:mod:`sim.taskfile`): pads (landmarks) on the
left of the table, objects laid out at random on the right, and a tutor who puts each
object onto a pad, onto another object, or beside a pad or an object (a slot, turned or
not); in reproduction the objects lie anew and the pads may be moved and turned. The goal
is the demonstrated placements' relations, up to swapping look-alikes.

Families (:data:`FAMILIES`) are presets of :class:`Knobs`; any knob can be set for all
families (``--set twins=0.5``):

========  ==============================================================================
simple    2-4 boxes of random size and look, 1-2 pads; onto a pad, a box or beside a pad
shapes    hexagons, trapezoids and L-shapes beside boxes
small     small (25 mm) and thin (10 mm) boxes among ordinary ones
twins     look-alike twins (objects and pads): every member must be found
towers    towers of two or three tall boxes, on a pad or beside one
slots     slots beside pads and beside objects, turned up to 35 degrees, pads turned
moved     the pads moved and turned (up to 50 degrees) in reproduction
mixed     4-6 objects drawing on all of the above
========  ==============================================================================

Drawing is deterministic: task ``i`` of seed ``S`` comes from ``numpy.random.default_rng([S,
i, attempt])``, its family is ``families[i % len(families)]``, and a draw that fails its
check is drawn again with the next ``attempt``. The check (:mod:`sim.generator_check`)
lays the task out as episode seed 0 does, has the tutor perform the operations in the
demonstration and in the reproduction layout, and asks: every place within the arm's reach
(pick and place, and above them), no footprint overlapping another's, every object staying
where it was put, and the task's own success judged true on ground truth at the end.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Callable

import numpy as np

from sim.generator_draw import TaskDraw
from sim.generator_places import draw_task
from sim.taskfile import parse_task
from vsl.errors import VslError
from vsl.io import atomic_write_text

SHAPES = ("box", "hexagon", "trapezoid", "L")
SIZES = ("normal", "small", "thin", "tall")
LOOKS = ("blobs", "stripes", "checker", "letter", "label", "solid")
RELATIONS = ("on-pad", "on-object", "beside-pad", "beside-object")


@dataclass(frozen=True)
class Knobs:
    """What a family draws. Counts are inclusive ranges; chances are in [0, 1]; angles in degrees."""

    objects: tuple[int, int] = (2, 4)
    pads: tuple[int, int] = (1, 2)
    shapes: tuple[str, ...] = ("box",)
    sizes: tuple[str, ...] = ("normal",)
    looks: tuple[str, ...] = ("blobs", "stripes", "checker", "letter")
    pad_looks: tuple[str, ...] = ("blobs", "checker", "label", "stripes")
    relations: tuple[str, ...] = ("on-pad", "on-object", "beside-pad")
    twins: float = 0.0  # chance that an object gets a look-alike twin
    pad_twins: float = 0.0  # chance that two pads look alike
    towers: int = 2  # the most levels of a stack (1: nothing on an object)
    slot_turn: float = 0.0  # a slot's or a placement's turn relative to its reference, at most
    pad_turn: float = 15.0  # the pads' turn in the demonstration, at most
    moved: float = 0.5  # chance that the pads are moved in reproduction
    moved_turn: float = 25.0  # their turn there, at most


FAMILIES: dict[str, Knobs] = {
    "simple": Knobs(),
    "shapes": Knobs(shapes=("hexagon", "trapezoid", "L", "box"), relations=("on-pad", "beside-pad", "on-object")),
    "small": Knobs(sizes=("small", "thin", "normal"), objects=(2, 4)),
    "twins": Knobs(twins=0.7, pad_twins=0.4, objects=(2, 5), pads=(1, 2),
                   relations=("on-pad", "beside-pad", "on-object", "beside-object")),
    "towers": Knobs(sizes=("tall",), towers=3, objects=(2, 4), relations=("on-object", "on-pad", "beside-pad")),
    "slots": Knobs(relations=("beside-pad", "beside-object", "on-pad"), slot_turn=35.0, pad_turn=35.0,
                   objects=(2, 4)),
    "moved": Knobs(moved=1.0, moved_turn=50.0, relations=("on-pad", "beside-pad", "beside-object", "on-object")),
    "mixed": Knobs(objects=(4, 6), pads=(1, 2), shapes=SHAPES, sizes=SIZES, twins=0.3, pad_twins=0.2, towers=3,
                   relations=RELATIONS, slot_turn=25.0, pad_turn=25.0, moved=0.6, moved_turn=35.0),
}


def set_knob(knobs: Knobs, assignment: str) -> Knobs:
    """``knobs`` with one knob set from text ``NAME=VALUE``: ``objects=3-5``, ``shapes=box,L``,
    ``twins=0.5``, ``towers=3``."""
    name, sep, value = assignment.partition("=")
    name, value = name.strip().replace("-", "_"), value.strip()
    known = {f.name: f for f in fields(Knobs)}
    if not sep or name not in known:
        raise VslError(f"--set {assignment!r}: expected NAME=VALUE with NAME one of {', '.join(known)}")
    current = getattr(knobs, name)
    try:
        if isinstance(current, tuple) and isinstance(current[0], int):
            lo, _, hi = value.partition("-")
            new: object = (int(lo), int(hi or lo))
            if not 0 <= new[0] <= new[1]:  # type: ignore[index]
                raise ValueError
        elif isinstance(current, tuple):
            new = tuple(v.strip() for v in value.split(",") if v.strip())
            allowed = {"shapes": SHAPES, "sizes": SIZES, "looks": LOOKS, "pad_looks": LOOKS,
                       "relations": RELATIONS}[name]
            if not new or any(v not in allowed for v in new):
                raise VslError(f"--set {name}: expected some of {', '.join(allowed)}, got {value!r}")
        elif isinstance(current, int):
            new = int(value)
        else:
            new = float(value)
            if not math.isfinite(new) or new < 0 or (name in ("twins", "pad_twins", "moved") and new > 1):
                raise ValueError
    except ValueError:
        raise VslError(f"--set {name}: not a valid value: {value!r}") from None
    if name == "objects" and new[1] > 8 or name == "pads" and not 1 <= new[0] <= new[1] <= 3:  # type: ignore[index]
        raise VslError(f"--set {name}: {value!r} is more than the table holds (objects 0-8, pads 1-3)")
    return replace(knobs, **{name: new})


@dataclass(frozen=True)
class Generated:
    """A task that was written: its name, family, file and how many draws it took."""

    name: str
    family: str
    path: Path
    attempts: int


def generate_one(index: int, seed: int, family: str, knobs: Knobs, max_attempts: int = 40,
                 check: Callable[[str, str], list[str]] | None = None) -> tuple[TaskDraw, int]:
    """Task ``index`` of ``seed``: drawn until it passes its check (``check(text, name)``, the
    problems found, by default :func:`sim.generator_check.check_task_text`)."""
    if check is None:
        from sim.generator_check import check_task_text as check
    problems: list[str] = []
    for attempt in range(max_attempts):
        rng = np.random.default_rng([seed, index, attempt])
        draw = draw_task(f"{family}-{seed}-{index:03d}", family, knobs, rng, seed)
        if draw is None:
            problems = ["no room for its places"]
            continue
        problems = check(draw.text, draw.name)
        if not problems:
            return draw, attempt + 1
    raise VslError(f"task {index} of seed {seed} ({family}): no draw passed its check in {max_attempts} "
                   f"attempts (the last: {'; '.join(problems)})")


def generate(count: int, seed: int, out: Path, families: list[str] | None = None,
             settings: list[str] = (), progress: Callable[[int, int], None] | None = None) -> list[Generated]:
    """Draw ``count`` checked tasks into folder ``out`` (``FAMILY-SEED-III.toml``), round the
    ``families`` (default all), each family's knobs with ``settings`` (``NAME=VALUE``) applied."""
    families = list(families) if families else list(FAMILIES)
    for f in families:
        if f not in FAMILIES:
            raise VslError(f"unknown family {f!r} (known: {', '.join(FAMILIES)})")
    knobs = {}
    for f in families:
        k = FAMILIES[f]
        for s in settings:
            k = set_knob(k, s)
        knobs[f] = k
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for i in range(count):
        family = families[i % len(families)]
        draw, attempts = generate_one(i, seed, family, knobs[family])
        parse_task(draw.text, draw.name)  # what is written reads back
        path = out / f"{draw.name}.toml"
        atomic_write_text(path, draw.text)
        written.append(Generated(draw.name, family, path, attempts))
        if progress is not None:
            progress(i + 1, count)
    return written


__all__ = ["FAMILIES", "Generated", "Knobs", "LOOKS", "RELATIONS", "SHAPES", "SIZES", "generate", "generate_one",
           "set_knob"]
