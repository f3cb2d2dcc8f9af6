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

from dataclasses import dataclass, replace
from typing import Callable, Iterator, Sequence

import numpy as np

from vsl.errors import VslError
from vsl.perception.appearance import _looks, appearance, candidate_height, context_score, surface_level
from vsl.perception.candidates import Candidate, ObservationLike, SiftRansacMatcher, get_matcher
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


def frame_centre(observation: ObservationLike) -> np.ndarray:
    """Where the adaptive frame grows around: an object's own centre, or for a place the
    middle of its context (the reference the object is put against), so that a bigger frame
    takes in what lies on and around the reference before unrelated things farther off."""
    if getattr(observation, "kind", "pre") == "pre" or not len(observation.core):
        return observation.anchor
    return np.median(observation.core.xy, axis=0)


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


__all__ = ["Match", "MatchParams", "NotFoundError", "adaptive_frame", "appearance", "candidate_height",
           "context_score", "find_all", "find_best_match", "frame_centre", "surface_level"]
