"""Tasks are data: one TOML file per task, validated into the typed records of :mod:`sim.taskspec`.

The format, every key with its units and default, is docs/task-files.md (``vsl check FILE``
validates a file and says what it will do). A malformed file raises
:class:`vsl.errors.TaskFileError`, one line naming the file, the key and what is wrong, e.g.
``tower-of-hanoi.toml: objects[1].shape.box: expected 3 positive numbers (metres), got [0.1, 0.04]``.
"""

from __future__ import annotations

import math
import re
import tomllib
from importlib import resources
from pathlib import Path

from sim.taskreader import TaskReader, read_look, read_placement, read_pose, read_shape
from sim.taskspec import (CAPABILITIES, RELATIONS, TURNS, Interaction, LandmarkSpec, ObjectSpec, Placement, Sample,
                          Scoring, SuccessRelation, TaskSpec, TaskVariant, TutorMove)
from vsl.errors import TaskFileError


def parse_task(text: str, source: str) -> TaskSpec:
    """Parse and validate the TOML ``text`` of a task; ``source`` names it in errors."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise TaskFileError(f"{source}: not valid TOML: {e}") from None
    r = TaskReader(source, data)
    r.unknown_keys({"name", "description", "capabilities", "landmarks", "objects",
                    "demonstration", "reproduction", "success", "scoring", "interchangeable", "variants"})
    name = r.get("name", str)
    caps = r.get("capabilities", list, [])
    for c in caps:
        if c not in CAPABILITIES:
            raise r.fail(f"unknown capability {c!r} (one of {', '.join(CAPABILITIES)})", "capabilities")

    landmarks, objects = _landmarks(r), _objects(r)
    all_names = [b.name for b in landmarks] + [o.name for o in objects]
    dupes = sorted({n for n in all_names if all_names.count(n) > 1})
    if dupes:
        raise r.fail(f"duplicate body name {dupes[0]!r}")
    names, movable = set(all_names), {o.name for o in objects}

    demo_start, ops = _demonstration(r.sub("demonstration"), names, movable)
    repro_start, interaction = _reproduction(r, names, movable)
    success = _success(r.items("success"), names, movable)
    if not success:
        raise r.fail("a task needs at least one success relation", "success")
    variants = _variants(r, names, movable)
    scoring = _scoring(r)
    groups = _interchangeable(r, names)
    task = TaskSpec(name, r.get("description", str), tuple(caps), tuple(landmarks), tuple(objects),
                    demo_start, ops, repro_start, tuple(success), scoring, source, groups,
                    interaction, variants)
    _check_on_table(r, task)
    return task


def _body_name(r: TaskReader) -> str:
    """A landmark's or object's name: a word of letters, digits, ``-`` and ``_`` (it names the body
    in messages, results and pictures' file names)."""
    name = r.get("name", str)
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]*", name):
        raise r.fail(f"expected a name of letters, digits, '-' and '_' (starting with a letter or digit), "
                     f"got {name!r}", "name")
    return name


def _landmarks(r: TaskReader) -> list[LandmarkSpec]:
    landmarks = []
    for lr in r.items("landmarks", []):
        lr.unknown_keys({"name", "shape", "look", "pose", "solid", "dynamic"})
        landmarks.append(LandmarkSpec(_body_name(lr), read_shape(lr.sub("shape")), read_look(lr.sub("look")),
                                      read_pose(lr, "pose"), lr.get("solid", bool, True),
                                      lr.get("dynamic", bool, False)))
    return landmarks


def _objects(r: TaskReader) -> list[ObjectSpec]:
    objects = []
    for orr in r.items("objects"):
        orr.unknown_keys({"name", "shape", "look", "mass", "symmetry_deg"})
        mass = orr.get("mass", float, 0.1)
        if mass <= 0:
            raise orr.fail("expected a positive mass (kg)", "mass")
        sym = orr.get("symmetry_deg", float, 360.0)
        if sym <= 0 or sym > 360:
            raise orr.fail("expected a yaw period in (0, 360] degrees", "symmetry_deg")
        objects.append(ObjectSpec(_body_name(orr), read_shape(orr.sub("shape")), read_look(orr.sub("look")),
                                  mass, math.radians(sym)))
    if not objects:
        raise r.fail("a task needs at least one object", "objects")
    return objects


def _demonstration(demo: TaskReader, names: set[str], movable: set[str]
                   ) -> tuple[tuple[Placement | Sample, ...], tuple[Placement, ...]]:
    """The start placements and the tutor's operations of ``[demonstration]``."""
    demo.unknown_keys({"start", "operations"})
    demo_start = tuple(read_placement(p, names, movable) for p in demo.items("start", []))
    ops = []
    for p in demo.items("operations"):
        op = read_placement(p, names, movable)
        if isinstance(op, Sample) or op.object not in movable:
            raise p.fail("an operation moves one object with 'on', 'near' or 'at'")
        ops.append(op)
    if not ops:
        raise demo.fail("a demonstration needs at least one operation", "operations")
    return demo_start, tuple(ops)


def _reproduction(r: TaskReader, names: set[str], movable: set[str]
                  ) -> tuple[tuple[Placement | Sample, ...], Interaction]:
    """The start placements and the tutor's part of ``[reproduction]`` (all optional)."""
    repro = r.sub("reproduction") if r.has("reproduction") else TaskReader(r.source, {}, "reproduction")
    repro.unknown_keys({"start", "turns", "tutor", "hidden", "classify"})
    repro_start = tuple(read_placement(p, names, movable) for p in repro.items("start", []))
    return repro_start, _interaction(repro, names, movable)


def _variants(r: TaskReader, names: set[str], movable: set[str]) -> tuple[TaskVariant, ...]:
    variants = []
    for vr in r.items("variants", []):
        vr.unknown_keys({"name", "description", "turns", "tutor", "hidden", "classify", "success", "start"})
        variants.append(TaskVariant(vr.get("name", str), vr.get("description", str, ""),
                                    _interaction(vr, names, movable),
                                    tuple(_success(vr.items("success", []), names, movable)),
                                    tuple(read_placement(p, names, movable) for p in vr.items("start", []))))
    return tuple(variants)


def _scoring(r: TaskReader) -> Scoring:
    sc = r.sub("scoring") if r.has("scoring") else TaskReader(r.source, {}, "scoring")
    sc.unknown_keys({"xy_tol", "yaw_tol_deg", "z_tol"})
    return Scoring(sc.get("xy_tol", float, 0.015), math.radians(sc.get("yaw_tol_deg", float, 8.0)),
                   sc.get("z_tol", float, 0.006))


def _interchangeable(r: TaskReader, names: set[str]) -> tuple[tuple[str, ...], ...]:
    """The groups of look-alike bodies; a body is in at most one."""
    groups = []
    for k, g in enumerate(r.get("interchangeable", list, [])):
        if not isinstance(g, list) or len(g) < 2 or not all(isinstance(n, str) for n in g):
            raise r.fail("expected a list of at least two body names", f"interchangeable[{k}]")
        for n in g:
            if n not in names:
                raise r.fail(f"unknown body {n!r}", f"interchangeable[{k}]")
            if any(n in other for other in groups):
                raise r.fail(f"{n!r} is in two groups", f"interchangeable[{k}]")
        groups.append(tuple(g))
    return tuple(groups)


def _interaction(r: TaskReader, names: set[str], movable: set[str]) -> Interaction:
    turns = r.get("turns", str, "none")
    if turns not in TURNS:
        raise r.fail(f"unknown turns {turns!r} (one of {', '.join(TURNS)})", "turns")
    moves = []
    for tr in r.items("tutor", []):
        if not isinstance(tr.data, dict):
            raise tr.fail("expected a table such as {after = 0, object = \"a\", on = \"b\"}")
        after = tr.data.get("after", 0)
        if not isinstance(after, int) or isinstance(after, bool) or after < 0:
            raise tr.fail(f"expected a turn count >= 0, got {after!r}", "after")
        body = TaskReader(tr.source, {k: v for k, v in tr.data.items() if k != "after"}, tr.path)
        placement = read_placement(body, names, movable)
        if (placement.names if isinstance(placement, Sample) else (placement.object,)) and not all(
                n in movable for n in (placement.names if isinstance(placement, Sample) else (placement.object,))):
            raise tr.fail("a tutor move puts objects (with 'on', 'near', 'at', or 'sample' in a region)")
        moves.append(TutorMove(after, placement))
    hidden = r.get("hidden", list, [])
    for n in hidden:
        if not isinstance(n, str):
            raise r.fail(f"expected object names, got {n!r}", "hidden")
        if n not in movable:
            raise r.fail(f"unknown object {n!r}", "hidden")
    return Interaction(turns, tuple(moves), tuple(hidden), r.get("classify", bool, False))


def _success(items: list["TaskReader"], names: set[str], movable: set[str]) -> list[SuccessRelation]:
    success = []
    for sr in items:
        sr.unknown_keys({"relation", "object", "support", "ref", "offset"})
        rel = sr.get("relation", str)
        if rel not in RELATIONS:
            raise sr.fail(f"unknown relation {rel!r} (one of {', '.join(RELATIONS)})", "relation")
        obj = sr.get("object", str)
        if obj not in movable:
            raise sr.fail(f"unknown object {obj!r}", "object")
        ref = sr.get("support" if rel == "on" else "ref", str)
        if ref not in names:
            raise sr.fail(f"unknown body {ref!r}", "support" if rel == "on" else "ref")
        off = (0.0, 0.0, 0.0)
        if sr.has("offset"):
            dx, dy, dyaw = sr.numbers("offset", 3)
            off = (dx, dy, math.radians(dyaw))
        success.append(SuccessRelation(rel, obj, ref, off))
    return success


def _laid_out(r: TaskReader, steps: tuple[Placement | Sample, ...], where: str, table: set[str]) -> set[str]:
    """The bodies on the table after ``steps`` (starting from ``table``); a placement onto or
    near a body that is not on the table is refused."""
    table = set(table)
    for k, step in enumerate(steps):
        if isinstance(step, Sample):
            table.update(step.names)
            continue
        ref = step.on or step.near
        if ref is not None and ref not in table:
            raise r.fail(f"{ref!r} is not on the table yet (lay it out earlier in this list)",
                         f"{where}[{k}].{'on' if step.on else 'near'}")
        table.add(step.object)
    return table


def _check_on_table(r: TaskReader, task: TaskSpec) -> None:
    """What the tutor moves in the demonstration, and what the success relations name in each
    reproduction, must be on the table: laid out by the start (else it lies off the table,
    out of the camera's view), or, in reproduction, brought in by the tutor."""
    landmarks = {b.name for b in task.landmarks}
    table = _laid_out(r, task.demo_start, "demonstration.start", landmarks)
    for k, op in enumerate(task.demo_operations):
        ref = op.on or op.near
        for key, name in (("object", op.object), ("on" if op.on else "near", ref)):
            if name is not None and name not in table:
                raise r.fail(f"{name!r} is not on the table when the tutor moves {op.object!r} "
                             "(lay it out in demonstration.start)", f"demonstration.operations[{k}].{key}")
    reproductions = [("success", "reproduction.start", task.repro_start, task.interaction, task.success)]
    for k, v in enumerate(task.variants):
        reproductions.append((f"variants[{k}].success" if v.success else "success",
                              f"variants[{k}].start" if v.start else "reproduction.start",
                              v.start or task.repro_start, v.interaction, v.success or task.success))
    for judged_by, where, start, interaction, success in reproductions:
        table = _laid_out(r, start, where, landmarks) - set(interaction.hidden)
        for move in interaction.tutor:
            step = move.placement
            table.update(step.names if isinstance(step, Sample) else (step.object,))
        for k, rel in enumerate(success):
            for key, name in (("object", rel.object), ("support" if rel.relation == "on" else "ref", rel.reference)):
                if name not in table:
                    raise r.fail(f"{name!r} is not on the table in the reproduction that starts from {where} "
                                 "(lay it out there, or have the tutor bring it in)", f"{judged_by}[{k}].{key}")


def _read_task_file(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except OSError as e:
        raise TaskFileError(f"{path}: cannot read task file: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise TaskFileError(f"{path}: not UTF-8 text (byte {e.start}: {e.object[e.start:e.start + 1]!r}); "
                            "save the task file as UTF-8") from None


def load_task_file(path: str | Path) -> TaskSpec:
    return parse_task(_read_task_file(Path(path)), str(path))


def catalogue() -> dict[str, str]:
    """Built-in task names and their one-line descriptions, from the packaged task files."""
    out = {}
    for entry in sorted(resources.files("sim.tasks").iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            spec = parse_task(entry.read_text(encoding="utf-8"), entry.name)
            out[spec.name] = spec.description
    return out


def task_text(name_or_path: str) -> tuple[str, str]:
    """The TOML text of a built-in task (by name) or of a task file (by path), and what names it
    in errors (the file's name or path)."""
    if name_or_path.endswith(".toml") or "/" in name_or_path:
        return _read_task_file(Path(name_or_path)), str(name_or_path)
    entry = resources.files("sim.tasks").joinpath(f"{name_or_path}.toml")
    if not entry.is_file():
        known = ", ".join(catalogue())
        raise TaskFileError(f"unknown task {name_or_path!r} (built-in tasks: {known})")
    return entry.read_text(encoding="utf-8"), entry.name


def load_task(name_or_path: str) -> TaskSpec:
    """Load a built-in task by name, or a task file by path."""
    return parse_task(*task_text(name_or_path))
