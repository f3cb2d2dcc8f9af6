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

from sim.taskreader import TaskReader, read_look, read_offset, read_placement, read_pose, read_shape
from sim.taskspec import (CAPABILITIES, RELATIONS, TURNS, Interaction, LandmarkSpec, ObjectSpec, Placement, Sample,
                          Scoring, SuccessRelation, TaskSpec, TaskVariant, TutorMove)
from vsl.errors import TaskFileError, VslError
from vsl.paths import MAX_NESTING, check_nesting, depth_of, read_text


def _toml(text: str, source: str) -> dict:
    """The TOML ``text`` parsed, within the nesting bound of :mod:`vsl.paths` (a byte-order mark taken)."""
    text = text.removeprefix("\ufeff")
    try:
        check_nesting(text, source, "toml")
        data = tomllib.loads(text)
    except VslError as e:
        raise TaskFileError(str(e)) from None
    except tomllib.TOMLDecodeError as e:
        raise TaskFileError(f"{source}: not valid TOML: {e}") from None
    except RecursionError:
        raise TaskFileError(f"{source}: nested too deeply to be a task file") from None
    if depth_of(data) > MAX_NESTING:
        raise TaskFileError(f"{source}: nested more than {MAX_NESTING} levels deep, more than a task file may be")
    return data


def parse_task(text: str, source: str) -> TaskSpec:
    """Parse and validate the TOML ``text`` of a task; ``source`` names it in errors."""
    r = TaskReader(source, _toml(text, source))
    r.unknown_keys({"name", "description", "capabilities", "landmarks", "objects",
                    "demonstration", "reproduction", "success", "scoring", "interchangeable", "variants"})
    name = _word(r, "name")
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
    groups = _interchangeable(r, names, movable)
    task = TaskSpec(name, r.get("description", str), tuple(caps), tuple(landmarks), tuple(objects),
                    demo_start, ops, repro_start, tuple(success), scoring, source, groups,
                    interaction, variants)
    _check_on_table(r, task)
    return task


def _word(r: TaskReader, key: str) -> str:
    """A name of a task, body or variant: a word of letters, digits, ``-`` and ``_`` of at most 64
    (it names the task or body in messages, results, study rows and pictures' file names)."""
    name = r.get(key, str)
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_-]{0,63}", name):
        raise r.fail(f"expected a name of letters, digits, '-' and '_' (starting with a letter or digit, at most "
                     f"64), got {name[:70]!r}", key)
    return name


def _body_name(r: TaskReader) -> str:
    return _word(r, "name")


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
        if not 0 < mass <= 10:
            raise orr.fail(f"expected a mass above 0 and at most 10 kg (what the arm may lift), got {mass:g}", "mass")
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
        variants.append(TaskVariant(_word(vr, "name"), vr.get("description", str, ""),
                                    _interaction(vr, names, movable),
                                    tuple(_success(vr.items("success", []), names, movable)),
                                    tuple(read_placement(p, names, movable) for p in vr.items("start", []))))
    return tuple(variants)


def _scoring(r: TaskReader) -> Scoring:
    sc = r.sub("scoring") if r.has("scoring") else TaskReader(r.source, {}, "scoring")
    sc.unknown_keys({"xy_tol", "yaw_tol_deg", "z_tol"})

    def above_zero(key: str, default: float, high: float, what: str) -> float:
        value = sc.get(key, float, default)
        if not 0 < value <= high:
            raise sc.fail(f"{what} must be above 0 and at most {high:g}, got {value:g}", key)
        return value

    return Scoring(above_zero("xy_tol", 0.015, 1.0, "a tolerance (metres)"),
                   math.radians(above_zero("yaw_tol_deg", 8.0, 180.0, "a tolerance (degrees)")),
                   above_zero("z_tol", 0.006, 1.0, "a tolerance (metres)"))


def _interchangeable(r: TaskReader, names: set[str], movable: set[str]) -> tuple[tuple[str, ...], ...]:
    """The groups of look-alike bodies: two or more, all objects or all landmarks (the robot moves
    one and not the other), each named once; a body is in at most one group."""
    groups = []
    for k, g in enumerate(r.get("interchangeable", list, [])):
        if not isinstance(g, list) or len(g) < 2 or not all(isinstance(n, str) for n in g):
            raise r.fail("expected a list of at least two body names", f"interchangeable[{k}]")
        for n in g:
            if n not in names:
                raise r.fail(f"unknown body {n!r}", f"interchangeable[{k}]")
            if g.count(n) > 1:
                raise r.fail(f"{n!r} is named twice in the group", f"interchangeable[{k}]")
            if any(n in other for other in groups):
                raise r.fail(f"{n!r} is in two groups", f"interchangeable[{k}]")
        kinds = {n in movable for n in g}
        if len(kinds) > 1:
            landmark = next(n for n in g if n not in movable)
            thing = next(n for n in g if n in movable)
            raise r.fail(f"mixes the landmark {landmark!r} with the object {thing!r}: look-alikes are all objects "
                         "or all landmarks", f"interchangeable[{k}]")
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
        if not isinstance(after, int) or isinstance(after, bool) or not 0 <= after < 10_000:
            raise tr.fail(f"expected a turn count from 0 to 9999, got {after!r}", "after")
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
        off = read_offset(sr) if sr.has("offset") else (0.0, 0.0, 0.0)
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
    """A task file's text: a regular file of at most :data:`vsl.paths.LIMITS` ``["task"]`` bytes of UTF-8."""
    try:
        return read_text(path, "task")
    except TaskFileError:
        raise
    except VslError as e:
        raise TaskFileError(str(e)) from None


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


def is_task_path(name_or_path: str) -> bool:
    """Whether a task is given by its file's path (else it is a built-in task's name)."""
    return name_or_path.endswith(".toml") or "/" in name_or_path


def task_text(name_or_path: str) -> tuple[str, str]:
    """The TOML text of a built-in task (by name) or of a task file (by path), and what names it
    in errors (the file's name or path)."""
    if is_task_path(name_or_path):
        return _read_task_file(Path(name_or_path)), str(name_or_path)
    entry = resources.files("sim.tasks").joinpath(f"{name_or_path}.toml")
    if not entry.is_file():
        known = ", ".join(catalogue())
        raise TaskFileError(f"unknown task {name_or_path!r} (built-in tasks: {known})")
    return entry.read_text(encoding="utf-8"), entry.name


def load_task(name_or_path: str) -> TaskSpec:
    """Load a built-in task by name, or a task file by path."""
    return parse_task(*task_text(name_or_path))
