"""Finding a learned observation in a world view: ``findBestMatch`` of Algorithm 4.7.

The matchers of :mod:`vsl.perception.candidates` (SIFT + RANSAC, or window search) propose candidates;
each must then look like the observation in the smallest frame (:func:`appearance`:
grey-level correlation and colour at the height of the matched surface).

:func:`find_best_match` takes the candidates of the smallest feasible frame and, with
the *adaptive frame* of the roof-placement experiment, grows the frame (1.5x a step,
up to the whole world) and compares the observation's wider context with the world's
around each candidate until a single candidate is left. The rotation angle of the
winner comes from the decomposition of eqs. 4.1–4.5 (:mod:`vsl.perception.homography`).
All positions are table metres (see :mod:`vsl.perception.view`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable, Iterator, Sequence

import cv2
import numpy as np

from vsl.errors import VslError
from vsl.perception.candidates import Candidate, ObservationLike, SiftRansacMatcher, get_matcher
from vsl.perception.colour import chroma_difference
from vsl.perception.footprints import features_mask
from vsl.perception.heights import at_height
from vsl.perception.homography import apply
from vsl.perception.match_params import MatchParams
from vsl.perception.view import TopView
from vsl.tolerances import DEFAULT, Tolerances


class NotFoundError(VslError):
    """An observation has no match in the world; ``observation`` is the one not found (if any),
    for a picture of why."""

    def __init__(self, message: str, observation: "ObservationLike | None" = None):
        super().__init__(message)
        self.observation = observation


@dataclass(frozen=True, eq=False)
class Match:
    """The best match of an observation: where its anchor is in the world and by how much it turned."""

    candidate: Candidate
    point: np.ndarray  # world (x, y) of the observation's anchor
    theta: float  # rotation of the world relative to the observation (radians)
    frame: float  # the frame side (m) at which the match was decided
    candidates: tuple[Candidate, ...] = ()
    frame_scores: tuple[tuple[float, tuple[float, ...]], ...] = ()  # per frame size: candidate scores

    @property
    def inliers(self) -> int:
        return self.candidate.inliers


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


def frame_centre(observation: ObservationLike) -> np.ndarray:
    """Where the adaptive frame grows around: an object's own centre, or for a place the
    middle of its context (the reference the object is put against), so that a bigger frame
    takes in what lies on and around the reference before unrelated things farther off."""
    if getattr(observation, "kind", "pre") == "pre" or not len(observation.core):
        return observation.anchor
    return np.median(observation.core.xy, axis=0)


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


def _whole_frame(observation: ObservationLike) -> ObservationLike:
    """The observation with the features of its whole captured frame, not its smallest one."""
    view, half = observation.view, observation.frame / 2
    feats = at_height(view, view.features(), observation.height).within(observation.anchor, half)
    if observation.exclude is not None and len(feats):
        feats = feats.subset(~features_mask(view, feats, observation.exclude))
    return replace(observation, core=feats) if len(feats) > len(observation.core) else observation  # type: ignore[type-var]


def _stages(world: TopView, observation: ObservationLike, params: MatchParams, fallback: bool,
            few: bool) -> Iterator[tuple[str, list[Candidate]]]:
    """The chosen matcher's candidates, then further searches in turn, each asked for only where
    none before it found a candidate that looks right (the caller verifies each stage's
    candidates by appearance before it asks for the next, and may ask on in any case): with ``few`` a smaller SIFT consensus (a small top of fine texture keeps few features
    at the canvas' resolution), with ``fallback`` a place's whole frame and window search.
    Features that agree on a wrong turn (a print that repeats when turned, a box's stripes) are
    no reason to stop searching: what they found looked different."""
    name = params.matcher
    if name == "auto":
        name = "sift" if len(observation.core) >= params.min_features else "template"
    cands = get_matcher(name).candidates(observation, world, params.max_candidates)
    yield name, cands
    if name != "sift":
        return
    if few and params.few_inliers < SiftRansacMatcher.min_inliers:
        yield name, SiftRansacMatcher(min_inliers=params.few_inliers).candidates(observation, world,
                                                                                 params.max_candidates)
    if fallback and observation.kind == "post":
        # a place's smallest frame may hold too little that the world still shows alike: the whole frame
        yield name, get_matcher(name).candidates(_whole_frame(observation), world, params.max_candidates)
    if fallback and params.matcher == "auto":
        yield "template", get_matcher("template").candidates(observation, world, params.max_candidates)


def _verified(world: TopView, observation: ObservationLike, params: MatchParams, tol: Tolerances,
              fallback: bool, few: bool, keep: Callable[[Candidate], bool] | None = None
              ) -> tuple[str, list[Candidate], list[tuple[Candidate, float, float, bool]]]:
    """The first stage of :func:`_stages` with a candidate that looks right (and that ``keep``
    keeps: one that is not a look-alike already put in place, whose twin a later stage may find):
    its matcher's name, its candidates and their looks (:func:`_looks`); else the first matcher's
    name and every stage's candidates and looks, none of them right."""
    first, tried, looked = None, [], []
    for name, cands in _stages(world, observation, params, fallback, few):
        first = first or name
        looks = _looks(world, observation, cands, params, tol)
        if any(ok and (keep is None or keep(c)) for c, *_, ok in looks):
            return name, cands, looks
        tried += cands
        looked += looks
    return first or "", tried, looked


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
    features agree on the wrong one of those turns, which its colours and sides then tell."""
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
        out.append((c, ncc, chroma, passes(ncc, chroma)))
    return out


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


def find_all(world: TopView, observation: ObservationLike, params: MatchParams | None = None,
             tol: Tolerances = DEFAULT, few: bool = False, want: int = 1, search: bool | None = None
             ) -> list[Candidate]:
    """Every place in ``world`` that looks like ``observation`` (verified candidates, best first),
    for counting and telling apart look-alike objects. With ``few``, where SIFT's usual consensus
    finds nothing, a smaller one (``params.few_inliers``): for finding a thing known to be there,
    not for deciding whether two things look alike. Where fewer than ``want`` places (the things of
    this look there may be) are found, the next stages (and window search) are searched too and what
    they find elsewhere is added: a look-alike that keeps many features must not hide one that keeps few.
    ``search`` says whether those further stages run for a single thing too (by default only for
    more than one): for a thing known to be there that its features did not find."""
    params = params or MatchParams()
    found: list[Candidate] = []
    for _, cands in _stages(world, observation, params, want > 1 if search is None else search, few):
        seen = [apply(f.transform, observation.anchor) for f in found]
        found += [c for c, _, _, ok in _looks(world, observation, cands, params, tol) if ok and all(
            np.linalg.norm(apply(c.transform, observation.anchor) - q) >= params.avoid_radius for q in seen)]
        if found and _places(found, observation, params.avoid_radius) >= want:
            break
    return found


def _places(found: list[Candidate], observation: ObservationLike, apart: float) -> int:
    """How many places candidates ``found`` are at (those closer than ``apart`` are one)."""
    places: list[np.ndarray] = []
    for q in (apply(f.transform, observation.anchor) for f in found):
        places += [q] if all(np.linalg.norm(q - r) >= apart for r in places) else []
    return len(places)


def _put_there(world: TopView, observation: ObservationLike, c: Candidate, pts: np.ndarray,
               params: MatchParams, tol: Tolerances) -> bool:
    """Whether candidate ``c`` is one of the things the robot put in place at ``pts`` (x, y, top
    height or NaN)."""
    near = np.linalg.norm(pts[:, :2] - apply(c.transform, observation.anchor), axis=1) < params.avoid_radius
    if not near.any():
        return False
    tops = pts[near, 2]
    if np.isnan(tops).any():
        return True
    level = candidate_height(world, c, observation.anchor, params)
    if world.height is None:
        # without depth its height is the plane it was matched in, the learned top's, which may be
        # wrong by the thing's thickness (a side face seen wrong makes it flat): only a match above
        # the top put there is another thing (one on it)
        return bool(np.any(level < tops + tol.same_height))
    return bool(np.any(np.abs(tops - level) < tol.same_height))


def adaptive_frame(alive: Sequence[Candidate], score: Callable[[Candidate, float], float], side: float,
                   last: float, growth: float, margin: float
                   ) -> tuple[Candidate, float, list[tuple[float, tuple[float, ...]]]]:
    """The adaptive frame: ``score`` (the context's correlation) each candidate in a frame of
    ``side``, growing by ``growth`` up to ``last``; a candidate falls out once it trails the best
    by ``margin``. If several are left at ``last``, the one that trailed least at its worst wins
    (with two left: the one that led by most in the frame that told them apart best). Not the
    leader of the frame with the widest split between its first two: two look-alikes that both
    fit split by next to nothing in the frames that see the place, and a third that trails them
    there by almost the margin would win in a frame that sees only unrelated things.
    Returns the winner, the frame side it was decided at and each frame's scores."""
    history: list[tuple[float, tuple[float, ...]]] = []
    alive = list(alive)
    worst = [0.0] * len(alive)  # how far each candidate has trailed the best of a frame, at most
    while True:
        scores = [score(c, side) for c in alive]
        history.append((side, tuple(scores)))
        best = max(scores)
        worst = [max(w, best - sc) for w, sc in zip(worst, scores)]
        kept = [i for i, sc in enumerate(scores) if sc >= best - margin]
        alive, worst = [alive[i] for i in kept], [worst[i] for i in kept]
        if len(alive) == 1 or side >= last:
            return alive[int(np.argmin(worst))], side, history
        side = min(side * growth, last)


def find_best_match(world: TopView, observation: ObservationLike, params: MatchParams | None = None,
                    what: str = "observation", avoid: Sequence[np.ndarray] = (),
                    tol: Tolerances = DEFAULT, consistent: Callable[[Candidate], bool] | None = None) -> Match:
    """The best match of ``observation`` in ``world`` (``findBestMatch``, Algorithm 4.7 lines 14–15).
    Without the adaptive frame the candidate with the most support in the smallest
    frame wins, as with a fixed search frame. Raises :class:`NotFoundError` naming
    ``what`` when nothing matches. Candidates whose anchor lies within ``params.avoid_radius`` of
    a point in ``avoid`` (objects the robot has put in place itself, as (x, y) or (x, y,
    top height); with a height only at that height) are not considered. Where ``consistent`` says
    some candidates agree with what else is known (:func:`vsl.execution.replay.company`), only those are.
    """
    params = params or MatchParams()
    # (x, y) or (x, y, top height): an object stacked on one put in place is not that one
    pts = np.array([np.append(np.asarray(q, float), np.nan)[:3] for q in avoid]) if avoid else None
    keep = (lambda c: not _put_there(world, observation, c, pts, params, tol)) if pts is not None else None
    if consistent is not None:  # (a twin that disagrees is passed over while a later stage may find one that agrees)
        keep = consistent if keep is None else (lambda c, k=keep: k(c) and consistent(c))
    name, cands, looks = _verified(world, observation, params, tol, fallback=True, few=True, keep=keep)
    if not cands:
        raise NotFoundError(f"{what}: no match in the world ({name} found no candidate)", observation)
    side = observation.min_frame
    history: list[tuple[float, tuple[float, ...]]] = []
    verified = [c for c, _, _, ok in looks if ok]
    if not verified:
        _, ncc, chroma, _ = max(looks, key=lambda lk: lk[1])
        raise NotFoundError(f"{what}: no match in the world (the best of {len(cands)} {name} candidates looks "
                            f"different: correlation {ncc:.2f}, colour difference {chroma:.0f})", observation)
    if keep is not None:
        free = [c for c in verified if keep(c)]
        if not free and pts is not None:
            raise NotFoundError(f"{what}: every match in the world is something already put in place "
                                f"({len(verified)} found)", observation)
        verified = free or verified  # (where none agrees, the adaptive frame decides among all)
    cands = verified
    top = max(c.score for c in cands)
    alive = [c for c in cands if c.score >= params.lookalike_ratio * top]
    if params.adaptive and len(alive) > 1:
        world_side = max(world.canvas.xmax - world.canvas.xmin, world.canvas.ymax - world.canvas.ymin)
        if not params.grow_to_world:
            # beyond 2-3 times the biggest object the frame holds the demonstration's arrangement
            # of unrelated things, which a new world does not repeat
            captured = getattr(observation, "frame", world_side)
            growth = params.object_frame_growth if getattr(observation, "kind", "pre") == "pre" \
                else params.place_frame_growth
            world_side = min(world_side, captured * growth)
            world_side = max(world_side, side)
        centre = frame_centre(observation)
        winner, side, history = adaptive_frame(
            alive, lambda c, s: context_score(observation, world, c, s, centre, params, tol), side, world_side,
            params.growth, params.keep_margin)
    else:
        winner = alive[0]
    point = apply(winner.transform, observation.anchor)
    return Match(winner, point, winner.theta, side, tuple(cands), tuple(history))
