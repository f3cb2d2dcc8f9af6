"""Window search (:class:`TemplateMatcher`): the observation's image patch slid over the world at
a set of turns and scored by normalised cross-correlation (:func:`vsl.perception.candidates.masked_ncc`),
for objects whose features do not find them; registered as the ``"template"`` matcher."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from vsl.perception.candidates import Candidate, ObservationLike, correlation, masked_ncc
from vsl.perception.homography import apply
from vsl.perception.view import TopView


@dataclass
class TemplateMatcher:
    """Window search: rotated templates of the observation scored by normalised cross-correlation.

    Both are searched in the views seen straight from above (:meth:`TopView.ortho`), so that an
    object on a tall stack is its own size and where it truly is; without depth an object's top
    alone, in the plane of its top (:meth:`TopView.in_plane`), since its sides show as they face the camera.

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

    def _template(self, observation: ObservationLike, world: TopView, at: float | None = None, top_only: bool = False
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray], float | None] | None:
        """The observation's patch, its mask and the true point its centre shows, the world's
        image and mask it is slid over, and the plane that shows the world (None: seen straight
        from above); None where the observation shows no patch. ``at``: the plane to show the world in (without depth);
        ``top_only``: an object's top face alone, with depth too (not what lay around it)."""
        demo = observation.view
        half = observation.min_frame / 2
        kind = getattr(observation, "kind", "pre")
        # without depth an object's top is compared where it truly is, in the plane of its top, and
        # alone (its sides show as they face the camera there, :meth:`TopView.in_plane`)
        face = getattr(observation, "face", None) if kind == "pre" and (demo.height is None or top_only) else None
        patch, pmask, middle = _patch(demo, observation.anchor, half, observation.exclude,
                                      observation.height if kind == "pre" else None, face)
        if patch is None:
            return None
        if at is None:
            at = getattr(observation, "world_plane", None)
        plane = (observation.height if at is None else at) if kind == "pre" and world.height is None \
            and world.camera is not None and observation.height > 0 else None
        full = (world.ortho("gray"), world.ortho("valid").astype(bool)) if plane is None else \
            (world.in_plane("gray", plane), world.in_plane("valid", plane))
        return patch, pmask, middle, full, plane

    def refine(self, observation: ObservationLike, world: TopView, candidate: Candidate, span_deg: float,
               reach: float) -> tuple[float, float, Candidate] | None:
        """Where ``candidate`` puts the observation, looked at by window: the correlation there,
        the best within ``span_deg`` of its turn (in steps of ``refine_step_deg``) and ``reach``
        (m) of its place, and that pose as a candidate (of ``candidate``'s method); None where the
        observation shows no patch. A few features agree on a turn to what their places' noise
        allows (on a 3 cm top a millimetre is several degrees); the whole top's pixels, to a degree."""
        made = self._template(observation, world, candidate.plane, top_only=True)
        if made is None:
            return None
        patch, pmask, middle, full, plane = made
        col, row = world.to_pixels(apply(candidate.transform, middle)[None])[0]
        ang = math.degrees(candidate.theta)
        here = self._best(full, patch, pmask, col, row, [ang], 0)
        span = np.arange(-span_deg, span_deg + 1e-9, self.refine_step_deg)
        best = self._best(full, patch, pmask, col, row, list(ang + span),
                          int(math.ceil(reach / world.canvas.resolution)))
        if here is None or best is None:
            return None
        t = self._transform(middle, world, best[1], best[2], best[3])
        return here[0], best[0], replace(candidate, transform=t, plane=plane)

    @staticmethod
    def _transform(middle: np.ndarray, world: TopView, col: float, row: float, ang: float) -> np.ndarray:
        """The table transform that puts the patch's centre (true point ``middle``) at the world's
        canvas pixel (col, row), turned by ``ang`` degrees."""
        # canvas rotation by +ang (image, y down) is a table rotation by -ang... image rows grow with -y
        theta = math.radians(ang)
        centre = world.to_table(np.array([col, row]))
        c, s = math.cos(theta), math.sin(theta)
        a = middle
        return np.array([[c, -s, centre[0] - (c * a[0] - s * a[1])], [s, c, centre[1] - (s * a[0] + c * a[1])],
                         [0, 0, 1.0]])

    def candidates(self, observation: ObservationLike, world: TopView, max_candidates: int = 6) -> list[Candidate]:
        half = observation.min_frame / 2
        made = self._template(observation, world)
        if made is None:
            return []
        patch, pmask, middle, full, plane = made
        f = self.downsample if min(patch.shape) >= self.downsample * self.min_coarse_side else 1
        small, small_mask = patch, pmask
        if f > 1:
            small = cv2.resize(patch, None, fx=1 / f, fy=1 / f, interpolation=cv2.INTER_AREA)
            small_mask = cv2.resize(pmask.astype(np.uint8), None, fx=1 / f, fy=1 / f,
                                    interpolation=cv2.INTER_NEAREST) > 0
            back = cv2.resize(small, patch.shape[::-1], interpolation=cv2.INTER_LINEAR)
            if not small_mask.any() or correlation(patch[pmask], back[pmask], flat=1.0) < self.min_coarse_likeness:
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
            t = self._transform(middle, world, col, row, ang)
            if any(np.linalg.norm(apply(c.transform, observation.anchor) - apply(t, observation.anchor)) < half
                   for c in out):
                continue
            out.append(Candidate(t, 0, score, self.name, plane=plane))
            if len(out) >= max_candidates:
                break
        return out

    def _refine(self, world: tuple[np.ndarray, np.ndarray], patch: np.ndarray, pmask: np.ndarray, col: float,
                row: float, ang: float, f: int, step: float) -> tuple[float, float, float, float] | None:
        """The best (score, col, row, angle) at the fine pixel within half a turn step of ``ang`` and
        a coarse pixel (and one more) of (``col``, ``row``)."""
        span = step / 2 if step > self.refine_step_deg else 0.0
        return self._best(world, patch, pmask, col, row, list(ang + np.arange(-span, span + 1e-9, self.refine_step_deg)),
                          f + 1)

    def _best(self, world: tuple[np.ndarray, np.ndarray], patch: np.ndarray, pmask: np.ndarray, col: float,
              row: float, angles: list[float], reach: int) -> tuple[float, float, float, float] | None:
        """The best (score, col, row, angle) at the fine pixel at one of ``angles`` and within
        ``reach`` pixels of (``col``, ``row``)."""
        image, valid = world
        best = None
        for a in angles:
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


def _rotated(image: np.ndarray, mask: np.ndarray, angle_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """A template and its mask turned by ``angle_deg`` about its centre (in its own frame)."""
    rot = cv2.getRotationMatrix2D(((image.shape[1] - 1) / 2, (image.shape[0] - 1) / 2), angle_deg, 1.0)
    tpl = cv2.warpAffine(image, rot, image.shape[::-1], flags=cv2.INTER_LINEAR)
    msk = cv2.warpAffine(mask.astype(np.uint8), rot, mask.shape[::-1], flags=cv2.INTER_NEAREST) > 0
    return tpl, msk


def _patch(view: TopView, centre: np.ndarray, half: float, exclude: np.ndarray | None,
           height: float | None = None, face: np.ndarray | None = None
           ) -> tuple[np.ndarray | None, np.ndarray, np.ndarray]:
    """The square of ``half`` round true table point ``centre`` as seen straight from above, its
    mask of what it shows (nothing of ``exclude``), and the true table point its centre shows
    (the square is whole pixels: within half a pixel of ``centre``). Without depth, a ``height`` above the table
    shows it in that plane (:meth:`TopView.in_plane`); a ``face`` (true corners) keeps only that polygon."""
    c0, r0 = view.to_pixels(centre - np.array([half, -half]))
    c1, r1 = view.to_pixels(centre + np.array([half, -half]))
    c0, r0 = max(0, int(round(c0))), max(0, int(round(r0)))
    c1, r1 = min(view.gray.shape[1], int(round(c1))), min(view.gray.shape[0], int(round(r1)))
    if c1 - c0 < 4 or r1 - r0 < 4:
        return None, np.zeros((0, 0), bool), np.asarray(centre, float)
    m, size = np.array([[1.0, 0, c0], [0, 1.0, r0], [0, 0, 1.0]]), (c1 - c0, r1 - r0)
    where = view.window_map(m, size)  # seen straight from above
    if where is None and height is not None and height > 0 and view.camera is not None:
        a = view.canvas.affine()
        m = a @ view.plane_map(height) @ np.linalg.inv(a) @ m
    patch = view.sample(view.gray, m, size, 0, where)
    mask = view.sample(view.valid, m, size, 0, where)
    if exclude is not None:
        mask &= ~view.sample(exclude, m, size, 0, where)
    if face is not None and len(face) >= 3:
        corners = view.to_pixels(np.asarray(face, float)) - np.array([c0, r0])
        inside = np.zeros(mask.shape, np.uint8)
        cv2.fillPoly(inside, [np.round(corners).astype(np.int32)], 1)
        mask &= inside > 0
    return patch, mask, view.to_table(np.array([c0 + (c1 - c0 - 1) / 2, r0 + (r1 - r0 - 1) / 2]))


__all__ = ["TemplateMatcher"]
