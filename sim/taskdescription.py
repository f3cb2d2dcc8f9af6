"""A task in words: what its file makes the simulator do, for ``vsl check`` (docs/task-files.md).

Lengths are said in millimetres and angles in degrees, poses in the table frame (x to the
robot's right, y away from it, yaw counter-clockwise seen from above).
"""

from __future__ import annotations

import math
import textwrap

from sim.taskspec import Interaction, LandmarkSpec, ObjectSpec, Placement, Sample, Scoring, SuccessRelation, TaskSpec

TURNS_IN_WORDS = {
    "none": "the robot works alone",
    "tutor-first": "the robot waits until it sees the tutor act, then works alone",
    "alternate": "the robot and the tutor take turns: before each of its turns the robot waits until it sees the "
                 "world change",
}


KEEP = "\u00a0"  # a space that wrapping keeps (between an operation's number and its words)


def _mm(v: float) -> str:
    return f"{1000 * v:.0f}" if abs(1000 * v - round(1000 * v)) < 0.05 else f"{1000 * v:.1f}"


def _deg(a: float) -> str:
    d = math.degrees(a)
    return f"{d:.0f}" if abs(d - round(d)) < 0.05 else f"{d:.1f}"


def _size(shape) -> str:
    length, width = shape.extent
    kind = "box" if shape.is_box else f"{len(shape.polygon)}-corner prism"
    return f"{kind} {_mm(length)} x {_mm(width)} x {_mm(shape.height)} mm"


def _look(look) -> str:
    colour = "#%02x%02x%02x" % look.color
    return f"{look.pattern} {colour}" + (f" {look.text!r}" if look.text else "")


def landmark_line(b: LandmarkSpec) -> str:
    x, y, yaw = b.pose
    painted = "" if b.solid else ", painted on the table"
    return f"{b.name}: {_size(b.shape)} ({_look(b.look)}{painted}) at ({_mm(x)}, {_mm(y)}) mm, {_deg(yaw)} deg"


def object_line(o: ObjectSpec) -> str:
    sym = "" if abs(o.symmetry - 2 * math.pi) < 1e-9 else f", the same every {_deg(o.symmetry)} deg of turn"
    return f"{o.name}: {_size(o.shape)} ({_look(o.look)}), {o.mass:g} kg{sym}"


def _offset(offset: tuple[float, float, float]) -> str:
    dx, dy, dyaw = offset
    turn = f", turned {_deg(dyaw)} deg from it" if abs(dyaw) > 1e-9 else ""
    return f"({_mm(dx)}, {_mm(dy)}) mm in its frame{turn}"


def placement_words(p: Placement, verb: str = "onto") -> str:
    """``small onto base2``, ``A beside baseline at (50, 50) mm ...`` or ``t12 at (-220, -40) mm, 0 deg``."""
    if p.at is not None:
        x, y, yaw = p.at
        return f"{p.object} at ({_mm(x)}, {_mm(y)}) mm, {_deg(yaw)} deg on the table"
    if p.on is not None:
        off = "" if p.offset == (0.0, 0.0, 0.0) else f", off centre by {_offset(p.offset)}"
        return f"{p.object} {verb} {p.on}{off}"
    return f"{p.object} beside {p.near} at {_offset(p.offset)}"


def sample_words(s: Sample) -> str:
    x0, y0, x1, y1 = s.region
    return (f"{', '.join(s.names)} at random in x {_mm(x0)}..{_mm(x1)} mm, y {_mm(y0)}..{_mm(y1)} mm, "
            f"yaw {_deg(s.yaw[0])}..{_deg(s.yaw[1])} deg, {_mm(s.gap)} mm clear of anything")


def start_words(steps: tuple[Placement | Sample, ...]) -> list[str]:
    return [sample_words(s) if isinstance(s, Sample) else placement_words(s, "on") for s in steps]


def relation_words(r: SuccessRelation) -> str:
    if r.relation == "on":
        off = "" if r.offset == (0.0, 0.0, 0.0) else f", off centre by {_offset(r.offset)}"
        return f"{r.object} on {r.reference}{off}"
    return f"{r.object} beside {r.reference} at {_offset(r.offset)}"


def scoring_words(s: Scoring) -> str:
    return (f"on ground truth, each object within {_mm(s.xy_tol)} mm, {_deg(s.yaw_tol)} deg and {_mm(s.z_tol)} mm "
            "of height of where it belongs, lying flat")


def interaction_words(i: Interaction) -> list[str]:
    out = [TURNS_IN_WORDS[i.turns]]
    if i.hidden:
        out.append(f"off the table at the start (in the tutor's hands): {', '.join(i.hidden)}")
    for m in i.tutor:
        when = "before the robot's first turn" if m.after == 0 else f"after the robot's turn {m.after}"
        what = sample_words(m.placement) if isinstance(m.placement, Sample) else placement_words(m.placement)
        out.append(f"the tutor, {when}: {what}")
    if i.classify:
        out.append("the robot classifies each thing it sees and does the demonstrated operation of its kind")
    return out


def off_table(task: TaskSpec, steps: tuple[Placement | Sample, ...], hidden: tuple[str, ...] = ()) -> list[str]:
    """The objects a start does not lay out (they lie off the table, out of view)."""
    laid = {n for s in steps for n in (s.names if isinstance(s, Sample) else (s.object,))} - set(hidden)
    return [o.name for o in task.objects if o.name not in laid and o.name not in hidden]


def _wrapped(title: str, items: list[str], width: int) -> list[str]:
    """``title: item; item; ...`` wrapped at ``width``, later lines indented under it."""
    lines = textwrap.wrap(f"{title}: {'; '.join(items)}", width, initial_indent="  ", subsequent_indent="      ",
                          break_on_hyphens=False)
    return [line.replace(KEEP, " ") for line in lines]


def describe(task: TaskSpec, built_in_variants: tuple[str, ...] = (), width: int = 100) -> list[str]:
    """What ``task`` makes the simulator do: a line per body, then a paragraph per part of the file."""
    out = [f"{task.name}: {task.description}"]
    out.append(f"  landmarks, seen and never moved by the robot ({len(task.landmarks)}):"
               + ("" if task.landmarks else " none"))
    out.extend(f"    {landmark_line(b)}" for b in task.landmarks)
    out.append(f"  objects ({len(task.objects)}):")
    out.extend(f"    {object_line(o)}" for o in task.objects)
    away = off_table(task, task.demo_start)
    out += _wrapped("demonstration start", start_words(task.demo_start) + (
        [f"off the table: {', '.join(away)}"] if away else []), width)
    out += _wrapped(f"the tutor's {len(task.demo_operations)} operations",
                    [f"{k}.{KEEP}{placement_words(op)}" for k, op in enumerate(task.demo_operations, 1)], width)
    away = off_table(task, task.repro_start, task.interaction.hidden)
    out += _wrapped("reproduction start, drawn anew for each seed", (start_words(task.repro_start) or [
        "nothing laid out"]) + ([f"off the table: {', '.join(away)}"] if away else []), width)
    out += _wrapped("during reproduction", interaction_words(task.interaction), width)
    groups = [" / ".join(g) for g in task.interchangeable]
    out += _wrapped(f"success, judged {scoring_words(task.scoring)}", [relation_words(r) for r in task.success] + (
        [f"up to swapping look-alikes {', '.join(groups)}"] if groups else []), width)
    for v in task.variants:
        items = [f"start {', '.join(start_words(v.start))}"] if v.start else []
        items += interaction_words(v.interaction)
        if v.success:
            items.append(f"success {', '.join(relation_words(r) for r in v.success)}")
        out += _wrapped(f"variant {v.name} ({v.description})" if v.description else f"variant {v.name}", items,
                        width)
    if built_in_variants:
        out += _wrapped("built-in variants", [", ".join(built_in_variants)], width)
    out += _wrapped("capabilities", [", ".join(task.capabilities) or "none named"], width)
    return out


__all__ = ["describe", "off_table", "placement_words", "relation_words", "sample_words"]
