"""Symbolic objects B: the instances a demonstration shows, typed and named by appearance.

Operations are chained into object instances (:func:`track`): an operation that picks
where an earlier one placed moves the same object. Instances and the landmarks of
:func:`vsl.learning.landmarks.detect_landmarks` are typed by appearance (:func:`typed_instances`):
two that match each other's features and colour and have the same size share a type, as
the three roofs do; distinct ones get their own. Moved objects must look alike over their
whole top face too (:func:`vsl.perception.faces.face_likeness`), about as alike as each looks to
itself before and after the tutor moved it: cards of one size and one frame share the
frame's features whatever is printed inside. Each instance says why it has its type
(``Instance.typing``). A type is named by colour and shape (``blue-bars``), an instance
after its type (``blue-bar``, or ``roof1``, ``roof2`` ... for look-alikes).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

import cv2
import numpy as np

from vsl.learning.landmarks import Landmark
from vsl.learning.task import LearnedOperation, LearnedTask, Observation
from vsl.perception.faces import FaceLikeness, face_likeness, moved
from vsl.perception.footprints import Footprint
from vsl.perception.homography import apply
from vsl.perception.matching import MatchParams, find_all
from vsl.perception.view import Features, TopView
from vsl.pictures.overlay import post_view
from vsl.settings import TypingParams
from vsl.tolerances import Tolerances

COLOURS = (("red", 0), ("orange", 20), ("yellow", 35), ("green", 70), ("teal", 90), ("blue", 112),
           ("purple", 145), ("pink", 165), ("red", 180))
DARK_VALUE, GREY_SATURATION, WHITE_VALUE = 70, 50, 180  # HSV levels (0-255) of dark, grey and white


@dataclass(frozen=True, eq=False)
class Instance:
    """One symbolic object B: a thing the tutor moved (or a landmark), and how it looks."""

    name: str
    type: str
    kind: str  # "object" or "landmark"
    observation: Observation  # its appearance, for finding it in a new world
    size: tuple[float, float]
    thickness: float
    operations: tuple[int, ...] = ()
    observation_yaw: float = 0.0  # its frame angle where its observation was taken
    polygon: np.ndarray | None = None  # its footprint there (table metres)
    top: float = 0.0  # the height of its top there
    typing: str = ""  # why it has its type: what it looked like, or unlike
    # its own frame's yaw less its type's frame's (the first look-alike's) for one pose: a
    # look-alike is found by one member's appearance, in that member's frame, and what was
    # learned of it is in its own (an L's or a square's footprint gives twins frames a quarter
    # turn apart, a hexagon's any turn)
    frame_turn: float = 0.0


@dataclass
class Track:
    """One moved object through the demonstration: where it was before each of its operations and after the last."""

    first: LearnedOperation
    poses: list[Footprint]
    operations: list[LearnedOperation] = field(default_factory=list)
    placed_view: TopView | None = None  # the view right after its first operation (the object at its place)


def track(learned: LearnedTask, tol: Tolerances) -> list[Track]:
    """Chain operations into moved instances: who was where, and when."""
    tracks: list[Track] = []
    for op in learned.operations:
        here = None
        for t in tracks:
            last = t.poses[-1]
            if np.linalg.norm(last.centre - op.pick.centre) < tol.same_place and \
                    abs(last.top - op.pick.top) < tol.same_height:
                here = t
        if here is None:
            here = Track(op, [op.pick], placed_view=_post_view(learned, op))
            tracks.append(here)
        yaw = here.poses[-1].yaw if len(here.poses) > 1 else op.pick.yaw
        here.poses.append(Footprint(op.place.centre, yaw + op.rotation, op.place.size, op.place.top, op.place.polygon))
        here.operations.append(op)
    return tracks


def _post_view(learned: LearnedTask, op: LearnedOperation) -> TopView | None:
    try:
        return post_view(learned, op)
    except ValueError:
        return None


def colour_name(view: TopView, polygon_xy: np.ndarray) -> str:
    """The name of the colour of what ``view`` shows inside the table polygon."""
    mask = np.zeros(view.gray.shape, np.uint8)
    cv2.fillPoly(mask, [np.round(view.to_pixels(polygon_xy)).astype(np.int32)], 1)
    hsv = cv2.cvtColor(view.rgb, cv2.COLOR_RGB2HSV)[mask.astype(bool)]
    if len(hsv) == 0:
        return "plain"
    sat, val = np.median(hsv[:, 1]), np.median(hsv[:, 2])
    if val < DARK_VALUE:
        return "dark"
    if sat < GREY_SATURATION:
        return "grey" if val < WHITE_VALUE else "white"
    hue = float(np.median(hsv[:, 0]))
    return min(COLOURS, key=lambda c: abs(c[1] - hue))[0]


@dataclass(frozen=True, eq=False)
class _Entry:
    """A landmark or moved object before it is typed and named."""

    kind: str  # "object" or "landmark"
    observation: Observation
    size: tuple[float, float]
    thickness: float
    colour: str
    yaw: float
    operations: tuple[int, ...]
    polygon: np.ndarray
    top: float
    itself: FaceLikeness | None = None  # how alike it looks to itself after it was moved (objects)


def _self_likeness(t: Track, match: MatchParams, tol: Tolerances) -> FaceLikeness | None:
    """How alike the object looks to itself: its face before its first operation against the view
    right after it, through the transform that finds it there (as another object is compared)."""
    op = t.first
    if t.placed_view is None or op.pick.polygon is None or op.place.polygon is None:
        return None
    found = [c for c in find_all(t.placed_view, op.pre_observation, match)
             if np.linalg.norm(apply(c.transform, op.pick.centre) - op.place.centre) < tol.same_place]
    motion = found[0].transform if found else moved(op.pick.centre, op.place.centre, op.rotation)
    return face_likeness(op.pre_observation.view, op.pick.polygon, op.pick.top, t.placed_view, op.place.polygon,
                         motion, op.place.top)


def _entries(landmarks: list[Landmark], tracks: list[Track], match: MatchParams, typing: TypingParams,
             tol: Tolerances) -> list[_Entry]:
    out = [_Entry("landmark", lm.observation, lm.size, max(lm.top, 0.001), colour_name(lm.observation.view, lm.polygon),
                  lm.yaw, (), lm.polygon, lm.top) for lm in landmarks]
    objects = [_Entry("object", t.first.pre_observation, t.first.pick.size, t.first.thickness,
                      colour_name(t.first.pre_observation.view, t.first.pick.polygon), t.first.pick.yaw,
                      tuple(o.index for o in t.operations), t.first.pick.polygon, t.first.pick.top) for t in tracks]
    # how alike each looks to itself only matters between two of one size (_same_look): objects all
    # of different sizes (the Hanoi disks) are not compared face to face, nor is it worked out
    tol_size = typing.object_size_tol
    if any(abs(a.size[0] - b.size[0]) <= tol_size and abs(a.size[1] - b.size[1]) <= tol_size
           for k, a in enumerate(objects) for b in objects[k + 1:]):
        objects = [replace(e, itself=_self_likeness(t, match, tol)) for e, t in zip(objects, tracks)]
    return out + objects


def _around(view: TopView, observation: Observation, centre: np.ndarray, top: float, slack: float) -> TopView:
    """``view`` with the features of the square only that ``observation``'s frame covers, turned any
    way, with its anchor within ``slack`` of ``centre`` on a top at ``top``: found there, they are
    computed there alone. The square is where the view sees that top (larger, and away from the
    point below the camera, the higher it is)."""
    seen = view.plane_xy(np.asarray(centre, float)[None, :], np.array([top]))[0]
    grow = 1.0 if view.camera is None else view.camera.height / max(view.camera.height - top, 1e-3)
    half = (observation.frame / 2 * np.sqrt(2) + slack) * grow
    corners = view.to_pixels(seen[None, :] + np.array([[-half, -half], [half, half]]))
    (c0, r0), (c1, r1) = np.floor(corners.min(axis=0)).astype(int), np.ceil(corners.max(axis=0)).astype(int) + 1
    return view.with_features(view.features_in_pixels(c0, r0, c1, r1))


def _same_look(a: _Entry, b: _Entry, match: MatchParams, typing: TypingParams, size_tol: float,
               tol: Tolerances) -> tuple[bool, str, float]:
    """Whether ``a`` is found in ``b``'s view right where ``b`` is, both have one size, and (for
    moved objects) their whole faces look about as alike as each looks to itself; why; and how
    ``a``'s appearance is turned there (radians, 0 where it is not found)."""
    if abs(a.size[0] - b.size[0]) > size_tol or abs(a.size[1] - b.size[1]) > size_tol:
        return False, "another size", 0.0
    near = [c for c in find_all(_around(b.observation.view, a.observation, b.observation.anchor, b.top, tol.same_place),
                                a.observation, match)
            if np.linalg.norm(apply(c.transform, a.observation.anchor) - b.observation.anchor) < tol.same_place]
    if not near:
        return False, "its features are not found there", 0.0
    if a.kind != "object":
        return True, "its features and colour are found there", near[0].theta
    likes = [face_likeness(a.observation.view, a.polygon, a.top, b.observation.view, b.polygon, c.transform, b.top)
             for c in near]
    k = max(range(len(likes)), key=lambda i: likes[i].share)
    best, theta = likes[k], near[k].theta
    selves = [e.itself for e in (a, b) if e.itself is not None and e.itself.features]
    if best.features < typing.face_features or not selves:
        return (best.chroma <= match.max_chroma, f"too plain to tell apart by pattern; colour difference {best.chroma:.0f}",
                theta)
    itself = min(f.share for f in selves)
    why = (f"{100 * best.share:.0f} % of the features of both faces match each other in place ({100 * itself:.0f} % "
           f"with itself after it was moved), colour difference {best.chroma:.0f}")
    return best.share >= typing.face_ratio * itself and best.chroma <= match.max_chroma, why, theta


def _heights_guessed(a: _Entry, b: _Entry, tol: Tolerances) -> bool:
    """Whether two moved objects' tops, from views without depth, differ by more than a height's tolerance."""
    views = (a.observation.view, b.observation.view)
    return a.kind == b.kind == "object" and all(v.height is None and v.camera is not None for v in views) \
        and abs(a.top - b.top) > tol.same_height


def _at_top(e: _Entry, top: float) -> _Entry:
    """A moved object seen without depth as if its top were at ``top``: where its views see it,
    its face, features and anchor lie in that plane."""
    obs, view = e.observation, e.observation.view

    def move(xy: np.ndarray, height: float) -> np.ndarray:
        xy = np.asarray(xy, float).reshape(-1, 2)
        return view.true_xy(view.plane_xy(xy, np.full(len(xy), height)), np.full(len(xy), top))

    core = obs.core
    if len(core):
        core = Features(move(core.xy, obs.height), core.descriptors, core.size, np.full(len(core), top), core.angle)
    face = move(obs.face, obs.height) if obs.face is not None else None
    moved_obs = replace(obs, anchor=move(obs.anchor, obs.height)[0], height=top, core=core, face=face)
    k = (view.pose.height - top) / (view.pose.height - e.top)
    return replace(e, observation=moved_obs, polygon=move(e.polygon, e.top), top=top,
                   size=(e.size[0] * k, e.size[1] * k))


def _group(entries: list[_Entry], match: MatchParams, typing: TypingParams,
           tol: Tolerances) -> tuple[list[int], list[int], list[str], list[float]]:
    """Each entry's type number, the representative entry of each type, why each entry has its
    type, and each entry's frame turn from its representative's (``Instance.frame_turn``)."""
    type_of: list[int] = []
    reps: list[int] = []
    why: list[str] = []
    turns: list[float] = []
    for k, e in enumerate(entries):
        size_tol = typing.object_size_tol if e.kind == "object" else typing.landmark_size_tol
        unlike = []
        for r in reps:
            f = entries[r]
            if f.kind != e.kind:
                continue
            # (theta: how e's appearance is turned where f is; f's pose is e.yaw + theta in e's frame)
            same, reason, theta = _same_look(e, f, match, typing, size_tol, tol)
            if not same:
                same, reason, back = _same_look(f, e, match, typing, size_tol, tol)
                theta = -back
            if not same and _heights_guessed(e, f, tol):
                # without depth a top's height is an estimate (a side face seen wrong makes a thing
                # flat): compared at one height, as alike as they look there
                same, again, theta = _same_look(_at_top(e, f.top), f, match, typing, size_tol, tol)
                reason = f"{reason}; at the top's height of #{r}: {again}"
            if same:
                type_of.append(type_of[r])
                why.append(f"looks like #{r}: {reason}")
                turns.append(float(np.arctan2(np.sin(e.yaw + theta - f.yaw), np.cos(e.yaw + theta - f.yaw))))
                break
            unlike.append(f"#{r}: {reason}")
        else:
            type_of.append(len(reps))
            reps.append(k)
            why.append("unlike " + "; ".join(unlike) if unlike else "the first of its kind")
            turns.append(0.0)
    return type_of, reps, why, turns


def _type_name(e: _Entry, typing: TypingParams) -> str:
    if e.kind == "landmark":
        shape = "pad" if e.size[0] > typing.pad_length else "marker"
    else:
        shape = "bar" if e.size[0] > typing.bar_aspect * e.size[1] else "block"
    return f"{e.colour}-{shape}"


def typed_instances(landmarks: list[Landmark], tracks: list[Track], match: MatchParams, typing: TypingParams,
                    tol: Tolerances) -> list[Instance]:
    """The landmarks, then the moved objects, as typed and named instances (see the module docstring)."""
    entries = _entries(landmarks, tracks, match, typing, tol)
    type_of, reps, why, turns = _group(entries, match, typing, tol)
    type_names: list[str] = []
    for r in reps:
        base = _type_name(entries[r], typing)
        name, n = base, 2
        while name + "s" in type_names:
            name, n = f"{base}-{n}", n + 1
        type_names.append(name + "s")  # a type is plural: the blue-bar is one of the blue-bars
    counts = {t: type_of.count(k) for k, t in enumerate(type_names)}
    seen: dict[str, int] = {}
    names = []
    for t in type_of:
        tname = type_names[t]
        seen[tname] = seen.get(tname, 0) + 1
        names.append(tname[:-1] if counts[tname] == 1 else f"{tname[:-1]}{seen[tname]}")
    # "#k" in the reasons becomes the name of entry k
    pattern = re.compile(r"#(\d+)")
    return [Instance(name, type_names[t], e.kind, e.observation, e.size, e.thickness, e.operations,
                     observation_yaw=e.yaw, polygon=e.polygon, top=e.top,
                     typing=pattern.sub(lambda m: names[int(m.group(1))], reason), frame_turn=turn)
            for e, t, name, reason, turn in zip(entries, type_of, names, why, turns)]


def typing_report(learned: LearnedTask, settings=None) -> list[dict]:
    """The moved objects of ``learned`` as the symbolic model will name and type them, each with
    why it has its type (what ``vsl learn`` prints)."""
    from vsl.learning.landmarks import detect_landmarks
    from vsl.settings import Settings

    s = settings if settings is not None else Settings()
    landmarks = detect_landmarks(learned, learned.fiducial_points, s.landmarks)
    instances = typed_instances(landmarks, track(learned, s.tolerances), s.match, s.typing, s.tolerances)
    return [{"name": i.name, "type": i.type, "operations": list(i.operations), "why": i.typing}
            for i in instances if i.kind == "object"]


__all__ = ["COLOURS", "Instance", "Track", "colour_name", "track", "typed_instances", "typing_report"]
