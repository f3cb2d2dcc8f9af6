"""Whether a candidate looks like the observation (:func:`appearance`: grey-level correlation and
colour, where things truly are), the height of what it matched, and the verification of a
stage's candidates (:func:`_looks`) that :mod:`vsl.perception.matching` does before it takes one."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Callable

import cv2
import numpy as np

from vsl.perception.candidates import Candidate, ObservationLike, SiftRansacMatcher
from vsl.perception.colour import chroma_difference
from vsl.perception.homography import apply
from vsl.perception.match_params import MatchParams
from vsl.perception.view import TopView
from vsl.perception.window import TemplateMatcher
from vsl.tolerances import DEFAULT, Tolerances

# ------------------------------------------------------------------------- context score

def candidate_height(world: TopView, candidate: Candidate, anchor: np.ndarray,
                     params: "MatchParams | None" = None) -> float:
    """Height of the matched surface in the world: where its matched features lie, else at the anchor;
    without depth, the plane it was matched in."""
    if world.height is None:
        return candidate.plane if candidate.plane is not None else 0.0
    if len(candidate.pairs[1]):
        p = params or MatchParams()
        heights = candidate.heights if len(candidate.heights) == len(candidate.pairs[1]) else \
            world.heights_at(candidate.pairs[1], iterations=3)
        return surface_level(heights, p.surface_gap, p.surface_share)
    return world.height_at(apply(candidate.transform, anchor))


def surface_level(heights: np.ndarray, gap: float = 0.004, share: float = 0.25) -> float:
    """The height of the surface that matched features lie on.

    Features at an object's edge often see the lower surface around it; the object's top
    is the highest group of feature heights (groups split where heights jump by more than
    ``gap``) that holds at least two features and ``share`` of them.
    """
    h = np.sort(np.asarray(heights, float))
    if len(h) == 0:
        return 0.0
    groups = np.split(h, np.flatnonzero(np.diff(h) > gap) + 1)
    need = max(2, int(np.ceil(share * len(h))))
    for g in reversed(groups):
        if len(g) >= min(need, len(h)):
            return float(np.median(g))
    return float(np.median(h))


def context_score(observation: ObservationLike, world: TopView, candidate: Candidate, side: float,
                  centre: np.ndarray | None = None, params: "MatchParams | None" = None,
                  tol: Tolerances = DEFAULT) -> float:
    """Normalised cross-correlation of the observation's frame of side ``side`` with the world
    seen through ``candidate`` (the world warped into the demonstration's frame).

    Both images are compared at the height of the observed surface (the object's top, or
    the support at the place), so that parallax does not shift one against the other.
    """
    return appearance(observation, world, candidate, side, centre, params, tol)[0]


def _window(view: TopView, height: float, t: np.ndarray, n: int) -> tuple[Callable[..., np.ndarray], bool]:
    """How a view shows the n x n frame whose pixel (col, row) is the true table point
    ``t @ (col, row, 1)``: with depth every pixel in the plane of its own height (what is truly
    there, :meth:`TopView.window_map`); without, through the plane z = ``height`` (the height the
    surface is believed to have). Returns the sampler of canvas images and whether it saw depth."""
    m = view.canvas.affine() @ t
    where = view.window_map(m, (n, n))
    if where is None:
        m = view.canvas.affine() @ view.plane_map(height) @ t
    return (lambda image, fill=0: view.sample(image, m, (n, n), fill, where)), where is not None


def appearance(observation: ObservationLike, world: TopView, candidate: Candidate, side: float,
               centre: np.ndarray | None = None, params: "MatchParams | None" = None,
               tol: Tolerances = DEFAULT) -> tuple[float, float]:
    """(grey-level NCC, mean chroma difference) of the frame of ``side`` against the world through
    ``candidate``; the chroma difference is the distance of the mean (a*, b*) colours in CIELAB,
    which a change in light intensity leaves nearly alone.

    Both are compared where things truly are (:func:`_window`), so that a top 20 cm above the
    table, seen larger and shifted, lines up with the same top seen lower, and what lies around
    it at other heights lines up too."""
    p = params or MatchParams()
    demo = observation.view
    half = side / 2
    res = demo.canvas.resolution
    n = max(8, int(round(side / res)))
    a = observation.anchor if centre is None else centre
    world_height = candidate_height(world, candidate, observation.anchor, p)
    # frame pixel (i, j) -> demo table -> world table -> world canvas pixel
    frame_to_demo = np.array([[res, 0, a[0] - half + res / 2], [0, -res, a[1] + half - res / 2], [0, 0, 1.0]])
    # the level of the matched surface (the object's top, or the reference's)
    demo_height = observation.height
    if getattr(observation, "kind", "pre") != "pre" and len(observation.core):
        demo_height = surface_level(observation.core.height, p.surface_gap, p.surface_share)
    dsee, ddepth = _window(demo, demo_height, frame_to_demo, n)
    wsee, wdepth = _window(world, world_height, candidate.transform @ frame_to_demo, n)
    dpatch, wpatch = dsee(demo.gray), wsee(world.gray)
    valid = dsee(demo.valid) & wsee(world.valid)
    if observation.exclude is not None:
        valid &= ~dsee(observation.exclude)
    face = getattr(observation, "face", None)
    if observation.kind == "pre" and not ddepth and face is not None:
        # without depth an object is compared on its top face: what lay around it may be elsewhere now
        corners = (np.linalg.inv(frame_to_demo) @ np.column_stack([face, np.ones(len(face))]).T)[:2].T
        inside = np.zeros((n, n), np.uint8)
        cv2.fillPoly(inside, [np.round(corners).astype(np.int32)], 1)
        valid &= inside > 0
    if observation.kind == "pre" and wdepth and side <= p.top_frame_ratio * observation.min_frame:
        # an object is compared where its top is seen, not where something else lies on it
        visible = np.abs(wsee(world.height, -1.0) - world_height) < tol.same_height
        # enough of its top must show of what showed in the demonstration (over a third of it),
        # whatever share of the square frame a long thin object covers; and it is its top that is
        # compared, not what lies around it at the height of a wrong match (the table)
        if ddepth:
            valid &= np.abs(dsee(demo.height, -1.0) - demo_height) < tol.same_height
        own = valid.sum()
        if (visible & valid).sum() < p.visible_share * max(own, 1) or (visible & valid).sum() < p.min_pixels:
            return 0.0, 0.0
        valid &= visible
    if valid.sum() < p.min_pixels:
        return 0.0, 0.0
    x = dpatch[valid].astype(np.float32)
    y = wpatch[valid].astype(np.float32)
    drgb, wrgb = dsee(demo.rgb), wsee(world.rgb)
    chroma = chroma_difference(cv2.cvtColor(drgb, cv2.COLOR_RGB2LAB), cv2.cvtColor(wrgb, cv2.COLOR_RGB2LAB), valid,
                                p.colour_cells, p.cell_share)
    x -= x.mean()
    y -= y.mean()
    den = float(np.sqrt((x * x).sum() * (y * y).sum()))
    if den < 1e-6:
        return (1.0 if float(np.abs(x - y).mean()) < p.flat_difference else 0.0), chroma
    return float((x * y).sum() / den), chroma


def _looks(world: TopView, observation: ObservationLike, cands: list[Candidate], params: MatchParams,
           tol: Tolerances = DEFAULT) -> list[tuple[Candidate, float, float, bool]]:
    """Each candidate with its appearance (correlation, colour difference) in the smallest frame and
    whether it passes: it must look like the observation, not merely share a few features, and an
    object must also keep its colour (a place's context is its reference plus whatever lies around).
    Without depth a top's guessed height puts it off by a parallax: one of the right colour is also
    compared shifted up to ``params.shift`` (a print of stripes 3 mm apart lines up again).
    An object that does not pass is also compared turned about its anchor by what leaves its
    outline where it is (a half turn; a quarter turn too for a square top,
    :func:`_outline_turns`): a print that repeats when turned so (stripes, a checker) lets its
    features agree on the wrong one of those turns, which its colours and sides then tell. An
    object's features' pose is then moved where its top's pixels fit best nearby (:func:`_refined`)."""
    colour = params.use_colour and getattr(observation, "kind", "pre") == "pre"

    def passes(ncc: float, chroma: float) -> bool:
        return ncc >= params.min_ncc and (not colour or chroma <= params.max_chroma)

    def looked(c: Candidate) -> tuple[Candidate, float, float]:
        ncc, chroma = appearance(observation, world, c, observation.min_frame, params=params, tol=tol)
        if world.height is None and ncc < params.min_ncc and (not colour or chroma <= params.max_chroma):
            steps = np.arange(-params.shift, params.shift + 1e-9, world.canvas.resolution)
            for moved in (np.array([[1, 0, dx], [0, 1, dy], [0, 0, 1.0]]) for dx in steps for dy in steps if dx or dy):
                shifted = replace(c, transform=moved @ c.transform)
                n2, ch2 = appearance(observation, world, shifted, observation.min_frame, params=params, tol=tol)
                if n2 > ncc and (not colour or ch2 <= params.max_chroma):
                    c, ncc, chroma = shifted, n2, ch2
        return c, ncc, chroma

    out = []
    for c in cands:
        c, ncc, chroma = looked(c)
        if not passes(ncc, chroma):
            for turn in _outline_turns(observation, params):
                alt = looked(replace(c, transform=c.transform @ _turn_about(observation.anchor, turn)))
                if passes(*alt[1:]) and (not passes(ncc, chroma) or alt[1] > ncc):
                    c, ncc, chroma = alt
        fine = _refined(world, observation, c, params)
        if fine is not c:  # (the pose its top's pixels fit best nearby, where it looks at least as alike)
            alt = looked(fine)
            if alt[1] >= ncc and (passes(*alt[1:]) or not passes(ncc, chroma)):
                c, ncc, chroma = alt
        out.append((c, ncc, chroma, passes(ncc, chroma)))
    return out


def _refined(world: TopView, observation: ObservationLike, c: Candidate, params: MatchParams) -> Candidate:
    """An object's candidate from its features, at the pose its whole top's pixels fit best nearby.

    A few features agree on a turn to what the noise of their places allows: on a top 3 cm
    across, a millimetre turns it by several degrees (a hexagon or an L found 10 degrees off). The
    top's pixels (:meth:`vsl.perception.window.TemplateMatcher.refine`) are looked at within the
    turn the features' orientations may disagree by and the distance their places may; their
    best pose there stands where it correlates ``params.refine_gain`` better than the features'."""
    if params.refine_turn_deg <= 0 or c.method != "sift" or getattr(observation, "kind", "pre") != "pre":
        return c
    sift = SiftRansacMatcher()
    span = min(params.refine_turn_deg, math.degrees(sift.angle_threshold))
    found = TemplateMatcher().refine(observation, world, c, span, sift.threshold)
    if found is None:
        return c
    here, best, refined = found
    return refined if best >= here + params.refine_gain else c


def _outline_turns(observation: ObservationLike, params: MatchParams) -> tuple[float, ...]:
    """The turns about an object's anchor that leave its outline where it was: a half turn, and a
    quarter turn either way for a top whose sides are within ``params.square_aspect`` of each
    other. None for a place's context."""
    if getattr(observation, "kind", "pre") != "pre":
        return ()
    face = getattr(observation, "face", None)
    if face is not None and len(face) == 4:
        sides = np.linalg.norm(np.roll(face, -1, axis=0) - face, axis=1)
        if min(sides[0], sides[1]) > 0 and max(sides[0], sides[1]) < params.square_aspect * min(sides[0], sides[1]):
            return (math.pi, math.pi / 2, -math.pi / 2)
    return (math.pi,)


def _turn_about(point: np.ndarray, angle: float) -> np.ndarray:
    """The table transform turning by ``angle`` about ``point``."""
    c, s = math.cos(angle), math.sin(angle)
    x, y = float(point[0]), float(point[1])
    return np.array([[c, -s, x - c * x + s * y], [s, c, y - s * x - c * y], [0, 0, 1.0]])


__all__ = ["appearance", "candidate_height", "context_score", "surface_level"]
