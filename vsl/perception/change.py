"""What changed between a pre-action and a post-action view: image subtraction and thresholding.

Section 4.4.2: the two rectified images are subtracted, the difference is thresholded
and cleaned, and its connected regions are the places where the tutor picked and
placed. Photographs taken one after the other differ in exposure and light as well: before
subtracting, the post-action image is brought to the pre-action one's brightness by a
smooth gain (:func:`match_exposure`) fitted where most of the table did not change. With depth, a region where the surface got lower is a pick (the object left)
and one where it got higher is a place.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vsl.perception.view import TopView, require_same_canvas


@dataclass(frozen=True)
class ChangeParams:
    colour_threshold: int = 40  # grey levels, largest channel difference
    height_threshold: float = 0.004  # metres
    min_area: float = 3e-4  # m^2, smaller regions are noise
    blur_sigma: float = 1.0  # canvas pixels
    merge_distance: float = 0.006  # regions closer than this are one region (m)
    exposure: bool = True  # bring the post-action image to the pre-action one's brightness first


@dataclass(frozen=True, eq=False)
class Region:
    """One connected changed region on the canvas."""

    mask: np.ndarray  # (h, w) bool
    area: float  # m^2
    centroid: np.ndarray  # plane (x, y), metres
    height_change: float  # mean post - pre height over the region (m), 0 without depth

    @property
    def bbox(self) -> tuple[int, int, int, int]:
        rows, cols = np.nonzero(self.mask)
        return int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1


@dataclass(frozen=True, eq=False)
class Change:
    mask: np.ndarray  # thresholded difference after cleaning
    difference: np.ndarray  # grey-level difference image (uint8), for pictures
    regions: tuple[Region, ...]  # largest first


def match_exposure(reference: np.ndarray, image: np.ndarray, valid: np.ndarray, step: int = 4,
                   rounds: int = 3) -> np.ndarray:
    """``image`` (RGB uint8) with the smooth gain that brings it to ``reference``'s brightness:
    ``exp(c0 + c1 u + c2 v)`` over the canvas (u, v in 0..1), fitted by least squares to the
    log ratio of grey levels where ``valid``, the points that disagree most (what moved) left
    out round by round. An image already as bright as the reference comes back unchanged."""
    h, w = valid.shape
    rows, cols = np.mgrid[0:h:step, 0:w:step]
    ref = reference[::step, ::step].astype(np.float32).mean(axis=2)
    img = image[::step, ::step].astype(np.float32).mean(axis=2)
    keep = valid[::step, ::step] & (ref > 16) & (img > 16) & (ref < 250) & (img < 250)
    if keep.sum() < 50:
        return image
    u, v = cols[keep] / max(w - 1, 1), rows[keep] / max(h - 1, 1)
    y = np.log(ref[keep]) - np.log(img[keep])
    A = np.column_stack([np.ones_like(u), u, v])
    use = np.ones(len(y), bool)
    for _ in range(rounds):
        coef, *_ = np.linalg.lstsq(A[use], y[use], rcond=None)
        r = np.abs(y - A @ coef)
        use = r <= max(np.quantile(r, 0.7), 0.01)
    if np.all(np.abs(coef) < 0.004):  # within a grey level or so: leave the image alone
        return image
    uu, vv = np.meshgrid(np.linspace(0, 1, w, dtype=np.float32), np.linspace(0, 1, h, dtype=np.float32))
    gain = np.exp(coef[0] + coef[1] * uu + coef[2] * vv)
    return np.clip(image.astype(np.float32) * gain[:, :, None], 0, 255).astype(np.uint8)


def detect_changes(pre: TopView, post: TopView, params: ChangeParams | None = None) -> Change:
    """Subtract ``post`` from ``pre`` and return the cleaned mask and its regions."""
    params = params or ChangeParams()
    require_same_canvas(pre, post)
    res = pre.canvas.resolution
    a = cv2.GaussianBlur(pre.rgb, (0, 0), params.blur_sigma)
    post_rgb = match_exposure(pre.rgb, post.rgb, pre.valid & post.valid) if params.exposure else post.rgb
    b = cv2.GaussianBlur(post_rgb, (0, 0), params.blur_sigma)
    d = cv2.absdiff(a, b)  # |a - b| per channel, and its largest channel (a twentieth of numpy's time)
    diff = np.maximum(np.maximum(d[:, :, 0], d[:, :, 1]), d[:, :, 2])
    mask = diff > params.colour_threshold
    dh = None
    if pre.height is not None and post.height is not None:
        dh = post.height - pre.height
        with np.errstate(invalid="ignore"):
            mask |= np.abs(dh) > params.height_threshold
    mask &= pre.valid & post.valid
    m8: np.ndarray = mask.astype(np.uint8)
    m8 = cv2.morphologyEx(m8, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    k = max(3, int(round(params.merge_distance / res)) | 1)
    m8 = cv2.morphologyEx(m8, cv2.MORPH_CLOSE, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k)))
    n, labels, stats, cents = cv2.connectedComponentsWithStats(m8, connectivity=8)
    regions = []
    for i in range(1, n):
        area = stats[i, cv2.CC_STAT_AREA] * res * res
        if area < params.min_area:
            continue
        rmask = labels == i
        change = 0.0
        if dh is not None:
            vals = dh[rmask]
            vals = vals[np.isfinite(vals)]
            change = float(vals.mean()) if len(vals) else 0.0
        regions.append(Region(rmask, float(area), pre.to_table(cents[i]), change))
    regions.sort(key=lambda r: -r.area)
    return Change(m8.astype(bool), diff, tuple(regions))
