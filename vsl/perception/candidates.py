"""Where in a world an observation may be: the matchers behind :func:`vsl.perception.matching.find_best_match`.

- :class:`SiftRansacMatcher` (the default, section 4.4.2): SIFT descriptors of the
  observation are matched to the world's, and RANSAC fits the transform ``T_sift``
  between their table positions. Repeated look-alike objects (three identical roofs)
  give several *instances*: RANSAC is run again on what the previous instance did not
  explain.
- :class:`TemplateMatcher` (window search): the observation's image patch is slid
  over the world at a set of rotations and scored by normalised cross-correlation,
  for objects with too few features.

Each proposes :class:`Candidate` transforms from the demonstration's table to the world's;
all positions are table metres (see :mod:`vsl.perception.view`).
"""

from __future__ import annotations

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


# ------------------------------------------------------------------------------ template

@dataclass
class TemplateMatcher:
    """Window search: rotated templates of the observation scored by normalised cross-correlation.

    Both are searched in the views seen straight from above (:meth:`TopView.ortho`), so that an
    object on a tall stack is its own size and where it truly is; without depth an object's top
    alone, in the plane of its top (:func:`_plane`), since its sides show as they face the camera.

    The search is coarse to fine. At ``downsample`` times the canvas' pixel, in turn steps that
    move the template's rim by ``rim_shift_px`` of its pixels (``angle_step_deg`` at most),
    whatever scores ``coarse_score`` is proposed; each proposal is then looked at at the canvas'
    own pixel, within half a step of its turn in steps of ``refine_step_deg`` and a coarse pixel
    of its place, and judged there by ``min_score``. A template the coarse pixel does not keep
    (seen there and back it correlates with itself less than ``min_coarse_likeness``: stripes
    3 mm apart alias into others) is searched at the canvas' pixel from the start. A fine print
    correlates only within a degree or two of its turn and a pixel of its place."""

    name: str = "template"
    angle_step_deg: float = 10.0  # the coarse turn step at most ...
    rim_shift_px: float = 2.0  # ... and smaller where it would move the template's rim by more pixels than this
    min_step_deg: float = 3.0  # ... but not below this
    min_score: float = 0.6
    downsample: int = 2
    coarse_score: float = 0.35  # at the coarse pixel and turn step, this proposes a place to look at finely
    refine_step_deg: float = 1.0
    min_coarse_side: int = 16  # a template smaller than this (coarse pixels) is searched at the fine pixel ...
    min_coarse_likeness: float = 0.9  # ... and one that, seen at the coarse pixel, correlates less with itself
    min_template_pixels: int = 20  # a rotated template must keep this many pixels
    suppression: float = 0.5  # around a peak, this share of the template's side is no other peak
    min_overlap: float = 0.5  # a window must see this share of the template's pixels

    def candidates(self, observation: ObservationLike, world: TopView, max_candidates: int = 6) -> list[Candidate]:
        demo = observation.view
        half = observation.min_frame / 2
        kind = getattr(observation, "kind", "pre")
        # without depth an object's top is compared where it truly is, in the plane of its top, and
        # alone (its sides show as they face the camera there, :func:`_plane`)
        face = getattr(observation, "face", None) if kind == "pre" and demo.height is None else None
        patch, pmask = _patch(demo, observation.anchor, half, observation.exclude,
                              observation.height if kind == "pre" else None, face)
        if patch is None:
            return []
        at = getattr(observation, "world_plane", None)
        plane = (observation.height if at is None else at) if kind == "pre" and world.height is None \
            and world.camera is not None and observation.height > 0 else None
        full = (world.ortho("gray"), world.ortho("valid").astype(bool)) if plane is None else \
            (_plane(world, world.gray, plane), _plane(world, world.valid, plane))
        f = self.downsample if min(patch.shape) >= self.downsample * self.min_coarse_side else 1
        small, small_mask = patch, pmask
        if f > 1:
            small = cv2.resize(patch, None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_AREA)
            small_mask = cv2.resize(pmask.astype(np.uint8), None, fx=1 / f, fy=1 / f,
                                    interpolation=cv2.INTER_NEAREST) > 0
            back = cv2.resize(small, patch.shape[::-1], interpolation=cv2.INTER_LINEAR)
            if not small_mask.any() or _ncc(patch[pmask], back[pmask]) < self.min_coarse_likeness:
                f, small, small_mask = 1, patch, pmask  # a print finer than the coarse pixel: it is lost there
        coarse = full if f == 1 else (
            cv2.resize(full[0], None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_AREA),
            cv2.resize(full[1].astype(np.uint8), None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_NEAREST) > 0)
        # turns close enough that the template's rim moves by at most ``rim_shift_px`` of its pixels
        rim = 0.5 * math.hypot(*small.shape)
        step = float(np.clip(math.degrees(self.rim_shift_px / max(rim, 1.0)), self.min_step_deg, self.angle_step_deg))
        proposals: list[tuple[float, float, float, float]] = []  # score, col, row (fine pixels), angle (deg)
        for ang in np.arange(-180.0, 180.0, step):
            tpl, msk = _rotated(small, small_mask, ang)
            if msk.sum() < self.min_template_pixels or tpl.shape[0] >= coarse[0].shape[0] \
                    or tpl.shape[1] >= coarse[0].shape[1]:
                continue
            r = masked_ncc(coarse[0], coarse[1], tpl, msk, self.min_overlap)
            for _ in range(max_candidates):
                _, mx, _, loc = cv2.minMaxLoc(r)
                if mx < self.coarse_score:
                    break
                # a coarse pixel's centre in fine pixels
                proposals.append((float(mx), f * (loc[0] + (tpl.shape[1] - 1) / 2) + (f - 1) / 2,
                                  f * (loc[1] + (tpl.shape[0] - 1) / 2) + (f - 1) / 2, float(ang)))
                cv2.circle(r, loc, max(2, int(self.suppression * min(tpl.shape))), 0.0, -1)
        proposals.sort(key=lambda x: -x[0])
        apart = self.suppression * min(patch.shape)
        kept: list[tuple[float, float, float, float]] = []
        for p in proposals:  # one proposal per place and turn step
            if not any(math.hypot(p[1] - k[1], p[2] - k[2]) < apart and abs((p[3] - k[3] + 180) % 360 - 180)
                       < step for k in kept):
                kept.append(p)
            if len(kept) >= 3 * max_candidates:
                break
        refined = [self._refine(full, patch, pmask, col, row, ang, f, step) for _, col, row, ang in kept]
        found = sorted((x for x in refined if x is not None and x[0] >= self.min_score), key=lambda x: -x[0])
        out: list[Candidate] = []
        for score, col, row, ang in found:
            # canvas rotation by +ang (image, y down) is a table rotation by -ang... image rows grow with -y
            theta = math.radians(ang)
            centre = world.to_table(np.array([col, row]))
            if any(np.linalg.norm(apply(c.transform, observation.anchor) - centre) < half for c in out):
                continue
            c, s = math.cos(theta), math.sin(theta)
            a = observation.anchor
            t = np.array([[c, -s, centre[0] - (c * a[0] - s * a[1])], [s, c, centre[1] - (s * a[0] + c * a[1])],
                          [0, 0, 1.0]])
            out.append(Candidate(t, 0, score, self.name, plane=plane))
            if len(out) >= max_candidates:
                break
        return out

    def _refine(self, world: tuple[np.ndarray, np.ndarray], patch: np.ndarray, pmask: np.ndarray, col: float,
                row: float, ang: float, f: int, step: float) -> tuple[float, float, float, float] | None:
        """The best (score, col, row, angle) at the fine pixel within half a turn step of ``ang`` and
        a coarse pixel (and one more) of (``col``, ``row``)."""
        image, valid = world
        reach = f + 1
        best = None
        span = step / 2 if step > self.refine_step_deg else 0.0
        for a in ang + np.arange(-span, span + 1e-9, self.refine_step_deg):
            tpl, msk = _rotated(patch, pmask, float(a))
            h, w = tpl.shape
            if msk.sum() < self.min_template_pixels:
                continue
            c0, r0 = int(round(col - (w - 1) / 2)) - reach, int(round(row - (h - 1) / 2)) - reach
            c0, r0 = max(0, c0), max(0, r0)
            c1, r1 = min(image.shape[1], c0 + w + 2 * reach), min(image.shape[0], r0 + h + 2 * reach)
            if c1 - c0 < w or r1 - r0 < h:
                continue
            r = masked_ncc(image[r0:r1, c0:c1], valid[r0:r1, c0:c1], tpl, msk, self.min_overlap)
            _, mx, _, loc = cv2.minMaxLoc(r)
            if best is None or mx > best[0]:
                best = (float(mx), c0 + loc[0] + (w - 1) / 2, r0 + loc[1] + (h - 1) / 2, float(a))
        return best


def _ncc(a: np.ndarray, b: np.ndarray) -> float:
    """The correlation coefficient of two equal-length samples (1 where either is flat)."""
    x, y = a.astype(np.float64) - a.mean(), b.astype(np.float64) - b.mean()
    den = float(np.sqrt((x * x).sum() * (y * y).sum()))
    return float((x * y).sum() / den) if den > 1e-9 else 1.0


def _rotated(image: np.ndarray, mask: np.ndarray, angle_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """A template and its mask turned by ``angle_deg`` about its centre (in its own frame)."""
    rot = cv2.getRotationMatrix2D(((image.shape[1] - 1) / 2, (image.shape[0] - 1) / 2), angle_deg, 1.0)
    tpl = cv2.warpAffine(image, rot, image.shape[::-1], flags=cv2.INTER_LINEAR)
    msk = cv2.warpAffine(mask.astype(np.uint8), rot, mask.shape[::-1], flags=cv2.INTER_NEAREST) > 0
    return tpl, msk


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


def _plane(view: TopView, image: np.ndarray, height: float) -> np.ndarray:
    """A view without depth as the plane z = ``height`` shows it where it truly is: each canvas pixel
    from where the view sees that plane's point (a scaling about the nadir, :meth:`TopView.true_xy`)."""
    a = view.canvas.affine()
    return view.sample(image, a @ view.plane_map(height) @ np.linalg.inv(a), (view.canvas.width, view.canvas.height), 0)


def _patch(view: TopView, centre: np.ndarray, half: float, exclude: np.ndarray | None,
           height: float | None = None, face: np.ndarray | None = None) -> tuple[np.ndarray | None, np.ndarray]:
    """The square of ``half`` round true table point ``centre`` as seen straight from above, and
    its mask of what it shows (nothing of ``exclude``). Without depth, a ``height`` above the table
    shows it in that plane (:func:`_plane`), and a ``face`` (true corners) keeps only that polygon."""
    c0, r0 = view.to_pixels(centre - np.array([half, -half]))
    c1, r1 = view.to_pixels(centre + np.array([half, -half]))
    c0, r0 = max(0, int(round(c0))), max(0, int(round(r0)))
    c1, r1 = min(view.gray.shape[1], int(round(c1))), min(view.gray.shape[0], int(round(r1)))
    if c1 - c0 < 4 or r1 - r0 < 4:
        return None, np.zeros((0, 0), bool)
    m, size = np.array([[1.0, 0, c0], [0, 1.0, r0], [0, 0, 1.0]]), (c1 - c0, r1 - r0)
    where = view.window_map(m, size)  # seen straight from above
    if where is None and height is not None and height > 0 and view.camera is not None:
        a = view.canvas.affine()
        m = a @ view.plane_map(height) @ np.linalg.inv(a) @ m
    patch = view.sample(view.gray, m, size, 0, where)
    mask = view.sample(view.valid, m, size, 0, where)
    if exclude is not None:
        mask &= ~view.sample(exclude, m, size, 0, where)
    if face is not None and len(face) >= 3 and where is None:
        corners = view.to_pixels(np.asarray(face, float)) - np.array([c0, r0])
        inside = np.zeros(mask.shape, np.uint8)
        cv2.fillPoly(inside, [np.round(corners).astype(np.int32)], 1)
        mask &= inside > 0
    return patch, mask


# ------------------------------------------------------------------------------ registry

MATCHERS: dict[str, type] = {"sift": SiftRansacMatcher, "template": TemplateMatcher}


def get_matcher(name: str) -> Matcher:
    try:
        return MATCHERS[name]()
    except KeyError:
        raise VslError(f"unknown matcher {name!r} (known: {', '.join(sorted(MATCHERS))}, auto)") from None


__all__ = ["Candidate", "MATCHERS", "Matcher", "ObservationLike", "SiftRansacMatcher", "TemplateMatcher",
           "fit_similarity", "get_matcher", "masked_ncc", "one_point_consensus", "putative_matches"]
