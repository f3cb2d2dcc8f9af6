"""Where in a world an observation may be: the matchers behind :func:`vsl.perception.matching.find_best_match`.

- :class:`SiftRansacMatcher` (the default, section 4.4.2): SIFT descriptors of the
  observation are matched to the world's, and RANSAC fits the transform ``T_sift``
  between their table positions. Repeated look-alike objects (three identical roofs)
  give several *instances*: RANSAC is run again on what the previous instance did not
  explain.
- :class:`vsl.perception.window.TemplateMatcher` (window search): the observation's image
  patch is slid over the world at a set of rotations and scored by normalised
  cross-correlation (:func:`masked_ncc`), for objects with too few features.

Each proposes :class:`Candidate` transforms from the demonstration's table to the world's;
all positions are table metres (see :mod:`vsl.perception.view`).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from typing import Protocol

import cv2
import numpy as np

from vsl.errors import VslError
from vsl.perception.heights import at_height
from vsl.perception.homography import apply, decompose
from vsl.perception.view import Features, TopView


@dataclass(frozen=True, eq=False)
class Candidate:
    """One place in the world where an observation matches."""

    transform: np.ndarray  # 3x3, demonstration table (x, y) -> world table (x, y)
    inliers: int
    score: float
    method: str
    pairs: tuple[np.ndarray, np.ndarray] = (np.zeros((0, 2)), np.zeros((0, 2)))  # matched (demo, world) positions
    heights: np.ndarray = field(default_factory=lambda: np.zeros(0))  # heights of the matched world features (m), as the world's depth gave them
    plane: float | None = None  # without depth: the height of the plane the world was matched in (m)

    @property
    def theta(self) -> float:
        return decompose(self.transform).theta


class ObservationLike(Protocol):
    """What matching needs of an observation (see :class:`vsl.learning.task.Observation`)."""

    @property
    def kind(self) -> str: ...  # "pre": an object; "post": a place's context

    @property
    def view(self) -> TopView: ...

    @property
    def anchor(self) -> np.ndarray: ...

    @property
    def height(self) -> float: ...

    @property
    def frame(self) -> float: ...

    @property
    def min_frame(self) -> float: ...

    @property
    def core(self) -> Features: ...

    @property
    def exclude(self) -> np.ndarray | None: ...


class Matcher(Protocol):
    name: str

    def candidates(self, observation: ObservationLike, world: TopView, max_candidates: int) -> list[Candidate]:
        ...


# ----------------------------------------------------------------------------------- SIFT

def putative_matches(a: Features, b: Features, k: int = 4, max_distance: float = 320.0,
                     spread: float = 1.3, always: float = 250.0) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (ia, ib) of descriptor matches from ``a`` to ``b``.

    Lowe's ratio test would reject every match of an object that has an identical
    twin in the world, so each feature of ``a`` keeps its ``k`` nearest neighbours in
    ``b`` that are within ``spread`` times the nearest distance, or within ``always``
    (SIFT descriptor distance), and within ``max_distance``.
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
            if m.distance <= max(spread * best, always) and m.distance <= max_distance:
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


def distinct_matches(src: np.ndarray, dst: np.ndarray, radius: float, order: np.ndarray | None = None) -> np.ndarray:
    """The matches that are not another's again: each kept match lies farther than ``radius``
    from every match kept before it, at its source and at its destination (mask; taken in
    ``order``, e.g. the best fitting first, else as given).

    SIFT puts several keypoints at one spot, one per dominant orientation, and a match's
    neighbours in descriptor space are often those of one spot again: counted apart, a few
    spots that agree by chance pass for a consensus (six "agreeing features" that are three)."""
    keep = np.zeros(len(src), bool)
    for i in (range(len(src)) if order is None else order):
        kept = np.flatnonzero(keep)
        if not len(kept) or (np.linalg.norm(src[kept] - src[i], axis=1).min() > radius
                             and np.linalg.norm(dst[kept] - dst[i], axis=1).min() > radius):
            keep[i] = True
    return keep


def one_point_consensus(src: np.ndarray, src_angle: np.ndarray, dst: np.ndarray, dst_angle: np.ndarray,
                        threshold: float, angle_threshold: float) -> tuple[np.ndarray | None, np.ndarray]:
    """Rigid transform ``dst ~ R src + t`` with the most consistent matches.

    A SIFT keypoint carries an orientation, so a single match proposes a whole rigid
    transform of the table plane (rotation from the two orientations, translation from
    the two positions; both views are in metres, so the scale is 1). Every match is
    tried as a hypothesis (an exhaustive RANSAC over one-point samples) and scored by
    the matches that agree in position (``threshold``, m) and orientation
    (``angle_threshold``, rad); the best one is refined by least squares on its inliers (the
    matches that agree with it in position, and within twice that in orientation), then on the
    densest group of them (a repeated texture also agrees a period off).
    Returns (3x3 transform or None, inlier mask); the mask keeps one match per spot
    (:func:`distinct_matches`, within a quarter of ``threshold``, the one the transform fits
    best), so its count says how many places agree.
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
    # one more pass with the refined transform, whose turn the positions now give: a single
    # keypoint's orientation (noisy by 20 degrees at a corner) need agree only loosely with it
    pred = apply(t, src)
    inl = (np.linalg.norm(pred - dst, axis=1) < threshold) & \
        (np.abs(np.angle(np.exp(1j * (theta - math.atan2(t[1, 0], t[0, 0]))))) < 2 * angle_threshold)
    if inl.sum() >= 2:
        t = _rigid_fit(src[inl], dst[inl])
    # a repeated texture (stripes, checks) also agrees a period off, and a fit on both groups lies
    # between them: fit the densest group of residuals (within half the threshold of one another)
    idx = np.flatnonzero(inl)
    for _ in range(2):
        if len(idx) < 3:
            break
        r = apply(t, src[idx]) - dst[idx]
        close = np.linalg.norm(r[:, None] - r[None], axis=2) < threshold / 2
        group = close[int(np.argmax(close.sum(1)))]
        if group.sum() < 2 or group.all():
            break
        t = _rigid_fit(src[idx[group]], dst[idx[group]])
    idx = np.flatnonzero(inl)
    residual = np.linalg.norm(apply(t, src[idx]) - dst[idx], axis=1)
    inl = np.zeros(n, bool)
    inl[idx[distinct_matches(src[idx], dst[idx], threshold / 4, np.argsort(residual, kind="stable"))]] = True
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


def world_features(world: TopView, height: float) -> tuple[Features, float | None]:
    """The world's features where they truly are, and the plane they were put in.

    With depth each feature's own height places it (:class:`~vsl.perception.features.SiftExtractor`).
    Without depth every feature was seen where its ray meets the table; the surface looked
    for is taken to lie where it lay in the demonstration, in the plane z = ``height``, and
    the features are moved to where that plane puts them (the plane's homography is a
    scaling about the nadir, :meth:`TopView.true_xy`)."""
    wf = world.features()
    if world.height is not None or world.camera is None or not height > 0 or not len(wf):
        return wf, None
    return at_height(world, wf, height), float(height)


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
    neighbours: int = 4  # each observation feature keeps this many nearest world features ...
    max_distance: float = 320.0  # ... within this descriptor distance
    spread: float = 1.3  # ... and this many times the nearest one's
    neighbourhood: float = 0.45  # an instance explains the world features within this share of the frame ...
    min_neighbourhood: float = 0.015  # ... but at least this far (m)

    def candidates(self, observation: ObservationLike, world: TopView, max_candidates: int = 6) -> list[Candidate]:
        core = observation.core
        plane_at = getattr(observation, "world_plane", None)
        wf, plane = world_features(world, observation.height if plane_at is None else plane_at)
        ia, ib = putative_matches(core, wf, self.neighbours, self.max_distance, self.spread)
        out: list[Candidate] = []
        alive = np.ones(len(ia), bool)
        radius = max(self.neighbourhood * observation.min_frame, self.min_neighbourhood)  # one instance's own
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
            out.append(Candidate(t, n_unique, float(n_unique), self.name, (src[inl], dst[inl]),
                                 wf.height[ib[idx[inl]]], plane))
            # remove everything this instance explains; matches here that turn the observation
            # otherwise stay, as another reading of this place (a striped top also matches itself
            # half a turn round, and may have more such matches than right ones)
            centre = apply(t, observation.anchor)
            near = np.linalg.norm(wf.xy[ib] - centre, axis=1) < radius
            turn = np.angle(np.exp(1j * (wf.angle[ib] - core.angle[ia] - math.atan2(t[1, 0], t[0, 0]))))
            alive &= ~(near & (np.abs(turn) < self.angle_threshold))
            alive[idx[inl]] = False
        out.sort(key=lambda c: -c.score)
        return out


# ------------------------------------------------------------------------------ window search

def correlation(a: np.ndarray, b: np.ndarray, flat: float = 0.0) -> float:
    """The correlation coefficient of two equal-length samples; ``flat`` where either is flat."""
    x, y = a.astype(np.float64) - a.mean(), b.astype(np.float64) - b.mean()
    den = float(np.sqrt((x * x).sum() * (y * y).sum()))
    return float((x * y).sum() / den) if den > 1e-6 else flat


def masked_ncc(image: np.ndarray, valid: np.ndarray, template: np.ndarray, mask: np.ndarray,
               min_overlap: float = 0.5) -> np.ndarray:
    """``cv2.matchTemplate``'s normalised correlation coefficient at every window of ``image``,
    over the pixels both ``mask`` (the template's) and ``valid`` (the image's) keep: where the
    world image does not show the canvas (a camera held elsewhere sees less of the table than
    the demonstration's), its black is not compared with the template's table. A window that
    keeps less than ``min_overlap`` of the template's pixels scores 0."""
    m, w = mask.astype(np.float32), valid.astype(np.float32)
    x = (template.astype(np.float32) - float(template[mask].mean() if mask.any() else 0.0)) * m
    y = (image.astype(np.float32) - float(image[valid].mean() if valid.any() else 0.0)) * w

    def corr(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return cv2.matchTemplate(a, b, cv2.TM_CCORR).astype(np.float64)

    n = np.maximum(corr(w, m), 1.0)  # the pixels each window compares
    sx, sxx, sy, syy, sxy = corr(w, x), corr(w, x * x), corr(y, m), corr(y * y, m), corr(y, x)
    vx, vy = sxx - sx * sx / n, syy - sy * sy / n
    ok = (vx > 1e-3 * n) & (vy > 1e-3 * n)  # a flat window (or template) correlates with nothing
    r = np.zeros_like(n)
    r[ok] = (sxy[ok] - sx[ok] * sy[ok] / n[ok]) / np.sqrt(vx[ok] * vy[ok])
    r[n < min_overlap * float(m.sum()) - 0.5] = 0.0
    return r.astype(np.float32)


# ------------------------------------------------------------------------------ registry

MATCHERS: dict[str, str] = {"sift": "vsl.perception.candidates:SiftRansacMatcher",
                             "template": "vsl.perception.window:TemplateMatcher"}  # imported when asked for


def get_matcher(name: str) -> Matcher:
    if name not in MATCHERS:
        raise VslError(f"unknown matcher {name!r} (known: {', '.join(sorted(MATCHERS))}, auto)")
    module, cls = MATCHERS[name].split(":")
    return getattr(importlib.import_module(module), cls)()


__all__ = ["Candidate", "MATCHERS", "Matcher", "ObservationLike", "SiftRansacMatcher", "fit_similarity",
           "correlation", "distinct_matches", "get_matcher", "masked_ncc", "one_point_consensus", "putative_matches"]
