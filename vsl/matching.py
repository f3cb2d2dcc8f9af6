"""Finding a learned observation in a world view: ``findBestMatch`` of Algorithm 4.7.

Two matchers sit behind one small interface, :class:`Matcher`:

- :class:`SiftRansacMatcher` (the default, section 4.4.2): SIFT descriptors of the
  observation are matched to the world's, and RANSAC fits the transform ``T_sift``
  between their table positions. Repeated look-alike objects (three identical roofs)
  give several *instances*: RANSAC is run again on what the previous instance did not
  explain.
- :class:`TemplateMatcher` (window search): the observation's image patch is slid
  over the world at a set of rotations and scored by normalised cross-correlation,
  for objects with too few features.

:func:`find_best_match` takes the candidates of the smallest feasible frame and, with
the *adaptive frame* of the roof-placement experiment, grows the frame (1.5x a step,
up to the whole world) and compares the observation's wider context with the world's
around each candidate until a single candidate is left. The rotation angle of the
winner comes from the decomposition of eqs. 4.1–4.5 (:mod:`vsl.homography`).
All positions are table metres (see :mod:`vsl.view`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, Sequence

import cv2
import numpy as np

from vsl.errors import VslError
from vsl.homography import apply, decompose
from vsl.view import Features, TopView


class NotFoundError(VslError):
    """An observation has no match in the world; ``observation`` is the one not found (if any),
    for a picture of why."""

    def __init__(self, message: str, observation: "ObservationLike | None" = None):
        super().__init__(message)
        self.observation = observation


@dataclass(frozen=True, eq=False)
class Candidate:
    """One place in the world where an observation matches."""

    transform: np.ndarray  # 3x3, demonstration table (x, y) -> world table (x, y)
    inliers: int
    score: float
    method: str
    pairs: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 2)), np.zeros((0, 2)))  # matched (demo, world) positions

    @property
    def theta(self) -> float:
        return decompose(self.transform).theta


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


@dataclass(frozen=True, eq=False)
class ObservationLike(Protocol):
    """What matching needs of an observation (see :class:`vsl.learning.Observation`)."""

    kind: str  # "pre": an object; "post": a place's context
    view: TopView
    anchor: np.ndarray
    height: float
    min_frame: float
    core: Features
    exclude: np.ndarray | None


class Matcher(Protocol):
    name: str

    def candidates(self, observation: ObservationLike, world: TopView, max_candidates: int) -> list[Candidate]:
        ...


# ----------------------------------------------------------------------------------- SIFT

def putative_matches(a: Features, b: Features, k: int = 4, max_distance: float = 320.0,
                     spread: float = 1.3) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (ia, ib) of descriptor matches from ``a`` to ``b``.

    Lowe's ratio test would reject every match of an object that has an identical
    twin in the world, so each feature of ``a`` keeps its ``k`` nearest neighbours in
    ``b`` that are within ``spread`` times the nearest distance (and ``max_distance``).
    """
    if len(a) == 0 or len(b) == 0:
        return np.zeros(0, int), np.zeros(0, int)
    k = min(k, len(b))
    bf = cv2.BFMatcher(cv2.NORM_L2)
    knn = bf.knnMatch(a.descriptors, b.descriptors, k=k)
    ia, ib = [], []
    for row in knn:
        if not row:
            continue
        best = row[0].distance
        if best > max_distance:
            continue
        for m in row:
            if m.distance <= max(spread * best, 250.0) and m.distance <= max_distance:
                ia.append(m.queryIdx)
                ib.append(m.trainIdx)
    return np.asarray(ia, int), np.asarray(ib, int)


def fit_similarity(src: np.ndarray, dst: np.ndarray, threshold: float, model: str = "similarity",
                   ) -> tuple[np.ndarray | None, np.ndarray]:
    """RANSAC fit of ``dst ~ T src`` (metres); returns (3x3 T or None, inlier mask)."""
    if len(src) < 3:
        return None, np.zeros(len(src), bool)
    s, d = (src * 1000.0).astype(np.float32), (dst * 1000.0).astype(np.float32)
    thr = threshold * 1000.0
    if model == "homography" and len(src) >= 4:
        h, inl = cv2.findHomography(s, d, cv2.RANSAC, thr, maxIters=2000, confidence=0.995)
        if h is None:
            return None, np.zeros(len(src), bool)
        t = h
    else:
        a, inl = cv2.estimateAffinePartial2D(s, d, method=cv2.RANSAC, ransacReprojThreshold=thr,
                                             maxIters=2000, confidence=0.995, refineIters=10)
        if a is None:
            return None, np.zeros(len(src), bool)
        t = np.vstack([a, [0, 0, 1]])
    scale = np.diag([1e-3, 1e-3, 1.0])
    t = scale @ t @ np.linalg.inv(scale)
    return t, inl.ravel().astype(bool)


def one_point_consensus(src: np.ndarray, src_angle: np.ndarray, dst: np.ndarray, dst_angle: np.ndarray,
                        threshold: float, angle_threshold: float) -> tuple[np.ndarray | None, np.ndarray]:
    """Rigid transform ``dst ~ R src + t`` with the most consistent matches.

    A SIFT keypoint carries an orientation, so a single match proposes a whole rigid
    transform of the table plane (rotation from the two orientations, translation from
    the two positions; both views are in metres, so the scale is 1). Every match is
    tried as a hypothesis (an exhaustive RANSAC over one-point samples) and scored by
    the matches that agree in position (``threshold``, m) and orientation
    (``angle_threshold``, rad); the best one is refined by least squares on its inliers.
    Returns (3x3 transform or None, inlier mask).
    """
    n = len(src)
    if n == 0:
        return None, np.zeros(0, bool)
    theta = np.angle(np.exp(1j * (dst_angle - src_angle)))  # (n,) hypothesis rotations
    c, s = np.cos(theta), np.sin(theta)
    tx = dst[:, 0] - (c * src[:, 0] - s * src[:, 1])
    ty = dst[:, 1] - (s * src[:, 0] + c * src[:, 1])
    # predicted positions of every match under every hypothesis: (hyp, match)
    px = c[:, None] * src[None, :, 0] - s[:, None] * src[None, :, 1] + tx[:, None]
    py = s[:, None] * src[None, :, 0] + c[:, None] * src[None, :, 1] + ty[:, None]
    err = np.hypot(px - dst[None, :, 0], py - dst[None, :, 1])
    dang = np.abs(np.angle(np.exp(1j * (theta[None, :] - theta[:, None]))))
    agree = (err < threshold) & (dang < angle_threshold)
    counts = agree.sum(1)
    best = int(np.argmax(counts))
    inl = agree[best]
    t = _rigid_fit(src[inl], dst[inl])
    # one more pass with the refined transform
    pred = apply(t, src)
    inl = (np.linalg.norm(pred - dst, axis=1) < threshold) & \
        (np.abs(np.angle(np.exp(1j * (theta - math.atan2(t[1, 0], t[0, 0]))))) < angle_threshold)
    if inl.sum() >= 2:
        t = _rigid_fit(src[inl], dst[inl])
    return t, inl


def _rigid_fit(src: np.ndarray, dst: np.ndarray) -> np.ndarray:
    """Least-squares rotation and translation (no scale) taking ``src`` to ``dst`` (Kabsch in 2-D)."""
    if len(src) == 1:
        return np.array([[1.0, 0, dst[0, 0] - src[0, 0]], [0, 1.0, dst[0, 1] - src[0, 1]], [0, 0, 1.0]])
    ms, md = src.mean(0), dst.mean(0)
    a, b = src - ms, dst - md
    h = a.T @ b
    ang = math.atan2(h[0, 1] - h[1, 0], h[0, 0] + h[1, 1])
    c, s = math.cos(ang), math.sin(ang)
    r = np.array([[c, -s], [s, c]])
    t = md - r @ ms
    return np.array([[c, -s, t[0]], [s, c, t[1]], [0, 0, 1.0]])


@dataclass
class SiftRansacMatcher:
    """SIFT + RANSAC (section 4.4.2), several instances for look-alike objects.

    Positions are table metres on both sides, so the transform is rigid; each match's
    keypoint orientations make one-point hypotheses possible (:func:`one_point_consensus`).
    With ``model="homography"`` the paper's 8-dof ``T_sift`` is then fitted by RANSAC on
    the consensus set and decomposed as in eqs. 4.1–4.5.
    """

    name: str = "sift"
    threshold: float = 0.004  # position agreement, metres
    angle_threshold: float = math.radians(15.0)  # keypoint orientation agreement
    min_inliers: int = 6
    model: str = "rigid"  # or "homography"

    def candidates(self, observation: ObservationLike, world: TopView, max_candidates: int = 6) -> list[Candidate]:
        core = observation.core
        wf = world.features()
        ia, ib = putative_matches(core, wf)
        out: list[Candidate] = []
        alive = np.ones(len(ia), bool)
        radius = max(0.45 * observation.min_frame, 0.015)  # one instance's own neighbourhood
        while len(out) < max_candidates and alive.sum() >= self.min_inliers:
            idx = np.flatnonzero(alive)
            src, dst = core.xy[ia[idx]], wf.xy[ib[idx]]
            t, inl = one_point_consensus(src, core.angle[ia[idx]], dst, wf.angle[ib[idx]],
                                         self.threshold, self.angle_threshold)
            n_unique = 0 if t is None else len(np.unique(ia[idx[inl]]))
            if t is None or n_unique < self.min_inliers:
                break
            if self.model == "homography" and inl.sum() >= 8:
                h, _ = fit_similarity(src[inl], dst[inl], self.threshold, "homography")
                if h is not None:
                    t = h
            out.append(Candidate(t, n_unique, float(n_unique), self.name, (src[inl], dst[inl])))
            # remove everything this instance explains
            centre = apply(t, observation.anchor)
            near = np.linalg.norm(wf.xy[ib] - centre, axis=1) < radius
            alive &= ~near
            alive[idx[inl]] = False
        out.sort(key=lambda c: -c.score)
        return out


# ------------------------------------------------------------------------------ template

@dataclass
class TemplateMatcher:
    """Window search: rotated templates of the observation scored by normalised cross-correlation."""

    name: str = "template"
    angle_step_deg: float = 10.0
    min_score: float = 0.6
    downsample: int = 2

    def candidates(self, observation: ObservationLike, world: TopView, max_candidates: int = 6) -> list[Candidate]:
        demo = observation.view
        half = observation.min_frame / 2
        patch, pmask = _patch(demo, observation.anchor, half, observation.exclude)
        if patch is None:
            return []
        f = self.downsample
        wimg = cv2.resize(world.gray, None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_AREA)
        tpl0 = cv2.resize(patch, None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_AREA)
        msk0 = cv2.resize(pmask.astype(np.uint8) * 255, None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_NEAREST)
        res = demo.canvas.resolution * f
        found: list[tuple[float, float, float, float]] = []  # score, col, row, theta
        for ang in np.arange(-180.0, 180.0, self.angle_step_deg):
            rot = cv2.getRotationMatrix2D(((tpl0.shape[1] - 1) / 2, (tpl0.shape[0] - 1) / 2), ang, 1.0)
            tpl = cv2.warpAffine(tpl0, rot, tpl0.shape[::-1], flags=cv2.INTER_LINEAR)
            msk = cv2.warpAffine(msk0, rot, msk0.shape[::-1], flags=cv2.INTER_NEAREST)
            if msk.sum() < 255 * 20 or tpl.shape[0] >= wimg.shape[0] or tpl.shape[1] >= wimg.shape[1]:
                continue
            r = cv2.matchTemplate(wimg, tpl, cv2.TM_CCOEFF_NORMED, mask=msk)
            r = np.nan_to_num(r, nan=0.0, posinf=0.0, neginf=0.0)
            for _ in range(max_candidates):
                _, mx, _, loc = cv2.minMaxLoc(r)
                if mx < self.min_score:
                    break
                found.append((float(mx), loc[0] + (tpl.shape[1] - 1) / 2, loc[1] + (tpl.shape[0] - 1) / 2,
                              math.radians(ang)))
                rad = max(2, int(0.5 * min(tpl.shape)))
                cv2.circle(r, loc, rad, 0.0, -1)
        found.sort(key=lambda x: -x[0])
        out: list[Candidate] = []
        for score, col, row, ang in found:
            # canvas rotation by +ang (image, y down) is a table rotation by -ang... image rows grow with -y
            theta = ang
            centre = world.to_table(np.array([col * f, row * f]))
            if any(np.linalg.norm(apply(c.transform, observation.anchor) - centre) < half for c in out):
                continue
            c, s = math.cos(theta), math.sin(theta)
            a = observation.anchor
            t = np.array([[c, -s, centre[0] - (c * a[0] - s * a[1])], [s, c, centre[1] - (s * a[0] + c * a[1])],
                          [0, 0, 1.0]])
            out.append(Candidate(t, 0, score, self.name))
            if len(out) >= max_candidates:
                break
        del res
        return out


def _patch(view: TopView, centre: np.ndarray, half: float, exclude: np.ndarray | None,
           ) -> tuple[np.ndarray | None, np.ndarray]:
    c0, r0 = view.to_pixels(centre - np.array([half, -half]))
    c1, r1 = view.to_pixels(centre + np.array([half, -half]))
    c0, r0 = max(0, int(round(c0))), max(0, int(round(r0)))
    c1, r1 = min(view.gray.shape[1], int(round(c1))), min(view.gray.shape[0], int(round(r1)))
    if c1 - c0 < 4 or r1 - r0 < 4:
        return None, np.zeros((0, 0), bool)
    patch = view.gray[r0:r1, c0:c1]
    mask = view.valid[r0:r1, c0:c1].copy()
    if exclude is not None:
        mask &= ~exclude[r0:r1, c0:c1]
    return patch, mask


# ------------------------------------------------------------------------- context score

def candidate_height(world: TopView, candidate: Candidate, anchor: np.ndarray) -> float:
    """Height of the matched surface in the world: where its matched features lie, else at the anchor."""
    if world.height is None:
        return 0.0
    if len(candidate.pairs[1]):
        return surface_level(world.heights_at(candidate.pairs[1], iterations=3))
    return world.height_at(apply(candidate.transform, anchor))


def surface_level(heights: np.ndarray, gap: float = 0.004) -> float:
    """The height of the surface that matched features lie on.

    Features at an object's edge often see the lower surface around it; the object's top
    is the highest group of feature heights (groups split where heights jump by more than
    ``gap``) that holds at least two features and a quarter of them.
    """
    h = np.sort(np.asarray(heights, float))
    if len(h) == 0:
        return 0.0
    groups = np.split(h, np.flatnonzero(np.diff(h) > gap) + 1)
    need = max(2, int(np.ceil(0.25 * len(h))))
    for g in reversed(groups):
        if len(g) >= min(need, len(h)):
            return float(np.median(g))
    return float(np.median(h))


def _seen_at(view: TopView, height: float) -> np.ndarray:
    """3x3 map true table (x, y) at ``height`` -> where the view sees it on the table plane."""
    if view.camera is None or height == 0.0:
        return np.eye(3)
    n, hc = view.camera.nadir, view.camera.height
    k = hc / (hc - min(height, 0.9 * hc))
    return np.array([[k, 0, n[0] * (1 - k)], [0, k, n[1] * (1 - k)], [0, 0, 1.0]])


def _chroma_difference(dlab: np.ndarray, wlab: np.ndarray, valid: np.ndarray, cells: int = 3) -> float:
    """How differently coloured two aligned patches are: the distance of their mean (a*, b*)
    colours, cell by cell on a coarse grid, the median over the cells. A two-coloured tile and
    another in two other colours can have the same mean colour; they differ cell by cell."""
    n = valid.shape[0]
    edges = np.linspace(0, n, cells + 1).astype(int)
    diffs = []
    for i in range(cells):
        for j in range(cells):
            m = valid[edges[i]:edges[i + 1], edges[j]:edges[j + 1]]
            if m.sum() < max(4, 0.1 * m.size):
                continue
            d = dlab[edges[i]:edges[i + 1], edges[j]:edges[j + 1]][m][:, 1:].astype(np.float32).mean(0)
            w = wlab[edges[i]:edges[i + 1], edges[j]:edges[j + 1]][m][:, 1:].astype(np.float32).mean(0)
            diffs.append(float(np.linalg.norm(d - w)))
    if not diffs:
        d = dlab[valid][:, 1:].astype(np.float32).mean(0)
        w = wlab[valid][:, 1:].astype(np.float32).mean(0)
        return float(np.linalg.norm(d - w))
    return float(np.median(diffs))


def frame_centre(observation: ObservationLike) -> np.ndarray:
    """Where the adaptive frame grows around: an object's own centre, or for a place the
    middle of its context (the reference the object is put against), so that a bigger frame
    takes in what lies on and around the reference before unrelated things farther off."""
    if getattr(observation, "kind", "pre") == "pre" or not len(observation.core):
        return observation.anchor
    return np.median(observation.core.xy, axis=0)


def context_score(observation: ObservationLike, world: TopView, candidate: Candidate, side: float,
                  centre: np.ndarray | None = None) -> float:
    """Normalised cross-correlation of the observation's frame of side ``side`` with the world
    seen through ``candidate`` (the world warped into the demonstration's frame).

    Both images are compared at the height of the observed surface (the object's top, or
    the support at the place), so that parallax does not shift one against the other.
    """
    return appearance(observation, world, candidate, side, centre)[0]


def appearance(observation: ObservationLike, world: TopView, candidate: Candidate, side: float,
               centre: np.ndarray | None = None) -> tuple[float, float]:
    """(grey-level NCC, mean chroma difference) of the frame of ``side`` against the world through
    ``candidate``; the chroma difference is the distance of the mean (a*, b*) colours in CIELAB,
    which a change in light intensity leaves nearly alone."""
    demo = observation.view
    half = side / 2
    res = demo.canvas.resolution
    n = max(8, int(round(side / res)))
    a = observation.anchor if centre is None else centre
    world_height = candidate_height(world, candidate, observation.anchor)
    # frame pixel (i, j) -> demo table -> world table -> world canvas pixel
    frame_to_demo = np.array([[res, 0, a[0] - half + res / 2], [0, -res, a[1] + half - res / 2], [0, 0, 1.0]])
    # align both at the level of the matched surface (the object's top, or the reference's)
    demo_height = observation.height
    if getattr(observation, "kind", "pre") != "pre" and len(observation.core):
        demo_height = surface_level(observation.core.height)
    m_demo = demo.canvas.affine() @ _seen_at(demo, demo_height) @ frame_to_demo
    m_world = world.canvas.affine() @ _seen_at(world, world_height) @ candidate.transform @ frame_to_demo
    dpatch = cv2.warpPerspective(demo.gray, m_demo, (n, n), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    wpatch = cv2.warpPerspective(world.gray, m_world, (n, n), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    valid = cv2.warpPerspective(demo.valid.astype(np.uint8), m_demo, (n, n),
                                flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP) > 0
    valid &= cv2.warpPerspective(world.valid.astype(np.uint8), m_world, (n, n),
                                 flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP) > 0
    if observation.exclude is not None:
        ex = cv2.warpPerspective(observation.exclude.astype(np.uint8), m_demo, (n, n),
                                 flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP) > 0
        valid &= ~ex
    if observation.kind == "pre" and world.height is not None and side <= 1.2 * observation.min_frame:
        # an object is compared where its top is seen, not where something else lies on it
        wh = cv2.warpPerspective(np.nan_to_num(world.height, nan=-1.0), m_world, (n, n),
                                 flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP)
        visible = np.abs(wh - world_height) < 0.006
        # enough of its top must show of what showed in the demonstration (over a third of it),
        # whatever share of the square frame a long thin object covers
        own = valid.sum()
        if demo.height is not None:
            dh = cv2.warpPerspective(np.nan_to_num(demo.height, nan=-1.0), m_demo, (n, n),
                                     flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP)
            own = (np.abs(dh - demo_height) < 0.006)[valid].sum()
        if (visible & valid).sum() < 0.35 * max(own, 1) or (visible & valid).sum() < 16:
            return 0.0, 0.0
        valid &= visible
    if valid.sum() < 16:
        return 0.0, 0.0
    x = dpatch[valid].astype(np.float32)
    y = wpatch[valid].astype(np.float32)
    drgb = cv2.warpPerspective(demo.rgb, m_demo, (n, n), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    wrgb = cv2.warpPerspective(world.rgb, m_world, (n, n), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP)
    chroma = _chroma_difference(cv2.cvtColor(drgb, cv2.COLOR_RGB2LAB), cv2.cvtColor(wrgb, cv2.COLOR_RGB2LAB), valid)
    x -= x.mean()
    y -= y.mean()
    den = float(np.sqrt((x * x).sum() * (y * y).sum()))
    if den < 1e-6:
        return (1.0 if float(np.abs(x - y).mean()) < 8 else 0.0), chroma
    return float((x * y).sum() / den), chroma


# ---------------------------------------------------------------------------- best match

MATCHERS: dict[str, type] = {"sift": SiftRansacMatcher, "template": TemplateMatcher}


def get_matcher(name: str) -> Matcher:
    try:
        return MATCHERS[name]()
    except KeyError:
        raise VslError(f"unknown matcher {name!r} (known: {', '.join(sorted(MATCHERS))}, auto)") from None


@dataclass(frozen=True)
class MatchParams:
    matcher: str = "auto"  # "sift", "template" or "auto" (template when the observation has few features)
    adaptive: bool = True
    growth: float = 1.5
    keep_margin: float = 0.2  # candidates within this NCC of the best survive a frame step
    lookalike_ratio: float = 0.3  # candidates with fewer features than this share of the best are not look-alikes
    min_ncc: float = 0.2  # a candidate must look at least this much like the observation in the smallest frame
    max_chroma: float = 12.0  # ... and differ by at most this in mean colour (CIELAB a*b* units)
    use_colour: bool = True
    grow_to_world: bool = False  # grow the adaptive frame up to the whole world, not to the captured frames
    place_frame_growth: float = 2.2  # a place's frame grows up to this many times its captured frame
    min_features: int = 8
    max_candidates: int = 6


def _raw_candidates(world: TopView, observation: ObservationLike, params: MatchParams,
                    fallback: bool) -> tuple[str, list[Candidate]]:
    """The chosen matcher's name and its candidates; with ``fallback``, window search when an
    automatically chosen SIFT finds nothing."""
    name = params.matcher
    if name == "auto":
        name = "sift" if len(observation.core) >= params.min_features else "template"
    cands = get_matcher(name).candidates(observation, world, params.max_candidates)
    if not cands and fallback and name == "sift" and params.matcher == "auto":
        cands = get_matcher("template").candidates(observation, world, params.max_candidates)
    return name, cands


def _looks(world: TopView, observation: ObservationLike, cands: list[Candidate], params: MatchParams,
           ) -> list[tuple[Candidate, float, float, bool]]:
    """Each candidate with its appearance (correlation, colour difference) in the smallest frame and
    whether it passes: it must look like the observation, not merely share a few features, and an
    object must also keep its colour (a place's context is its reference plus whatever lies around)."""
    colour = params.use_colour and getattr(observation, "kind", "pre") == "pre"
    out = []
    for c in cands:
        ncc, chroma = appearance(observation, world, c, observation.min_frame)
        out.append((c, ncc, chroma, ncc >= params.min_ncc and (not colour or chroma <= params.max_chroma)))
    return out


def find_all(world: TopView, observation: ObservationLike, params: MatchParams | None = None,
             ) -> list[Candidate]:
    """Every place in ``world`` that looks like ``observation`` (verified candidates, best first),
    for counting and telling apart look-alike objects."""
    params = params or MatchParams()
    _, cands = _raw_candidates(world, observation, params, fallback=False)
    return [c for c, _, _, ok in _looks(world, observation, cands, params) if ok]


def find_best_match(world: TopView, observation: ObservationLike, params: MatchParams | None = None,
                    what: str = "observation", avoid: Sequence[np.ndarray] = (),
                    avoid_radius: float = 0.02) -> Match:
    """The best match of ``observation`` in ``world`` (``findBestMatch``, Algorithm 4.7 lines 14–15).

    Without the adaptive frame the candidate with the most support in the smallest
    frame wins, as with a fixed search frame. Raises :class:`NotFoundError` naming
    ``what`` when nothing matches. Candidates whose anchor lies within ``avoid_radius`` of
    a point in ``avoid`` (objects the robot has put in place itself, as (x, y) or (x, y,
    top height); with a height only at that height) are not considered.
    """
    params = params or MatchParams()
    name, cands = _raw_candidates(world, observation, params, fallback=True)
    if not cands:
        raise NotFoundError(f"{what}: no match in the world ({name} found no candidate)", observation)
    side = observation.min_frame
    history: list[tuple[float, tuple[float, ...]]] = []
    looks = _looks(world, observation, cands, params)
    verified = [c for c, _, _, ok in looks if ok]
    if not verified:
        _, ncc, chroma, _ = max(looks, key=lambda lk: lk[1])
        raise NotFoundError(f"{what}: no match in the world (the best of {len(cands)} {name} candidates looks "
                            f"different: correlation {ncc:.2f}, colour difference {chroma:.0f})", observation)
    if avoid:
        # (x, y) or (x, y, top height): an object stacked on one put in place is not that one
        pts = np.array([np.append(np.asarray(q, float), np.nan)[:3] for q in avoid])

        def put_there(c: Candidate) -> bool:
            near = np.linalg.norm(pts[:, :2] - apply(c.transform, observation.anchor), axis=1) < avoid_radius
            if not near.any():
                return False
            tops = pts[near, 2]
            if np.isnan(tops).any() or world.height is None:
                return True
            return bool(np.any(np.abs(tops - candidate_height(world, c, observation.anchor)) < 0.006))

        free = [c for c in verified if not put_there(c)]
        if not free:
            raise NotFoundError(f"{what}: every match in the world is something already put in place "
                                f"({len(verified)} found)", observation)
        verified = free
    cands = verified
    top = max(c.score for c in cands)
    alive = [c for c in cands if c.score >= params.lookalike_ratio * top]
    if params.adaptive and len(alive) > 1:
        # grow the frame; a candidate falls out once it trails the best by ``keep_margin``. If
        # several are left at the size of the world, the frame that told them apart best decides.
        world_side = max(world.canvas.xmax - world.canvas.xmin, world.canvas.ymax - world.canvas.ymin)
        if not params.grow_to_world:
            # beyond 2-3 times the biggest object the frame holds the demonstration's arrangement
            # of unrelated things, which a new world does not repeat
            captured = getattr(observation, "frame", world_side)
            world_side = min(world_side, captured * (2.5 if getattr(observation, "kind", "pre") == "pre" else params.place_frame_growth))
            world_side = max(world_side, side)
        best_split: tuple[float, Candidate] | None = None
        centre = frame_centre(observation)
        while True:
            scores = [context_score(observation, world, c, side, centre) for c in alive]
            history.append((side, tuple(scores)))
            order = np.argsort(scores)[::-1]
            split = scores[order[0]] - scores[order[1]]
            if best_split is None or split > best_split[0]:
                best_split = (split, alive[order[0]])
            keep = [i for i, sc in enumerate(scores) if sc >= scores[order[0]] - params.keep_margin]
            alive = [alive[i] for i in keep]
            if len(alive) == 1 or side >= world_side:
                break
            side = min(side * params.growth, world_side)
        winner = alive[0] if len(alive) == 1 else best_split[1]
    else:
        winner = alive[0]
    point = apply(winner.transform, observation.anchor)
    return Match(winner, point, winner.theta, side, tuple(cands), tuple(history))
