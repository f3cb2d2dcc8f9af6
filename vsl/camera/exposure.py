"""Exposure: how much brighter one image of a scene is than another.

Photographs and video frames taken one after the other differ in exposure and light as well as
in what they show. :func:`exposure_gain` fits a smooth gain ``exp(c0 + c1 u + c2 v)`` over the
image (u, v in 0..1) to the log ratio of grey levels, leaving out round by round the points that
disagree most (what moved); :func:`match_exposure` applies it. Change detection
(:mod:`vsl.perception.change`) and the cutting of recordings (:mod:`vsl.camera.recording`) both
use it, so that a flicker of the light is never taken for motion.
"""

from __future__ import annotations

import numpy as np

FLAT = 0.004  # log-gain coefficients all below this: within a grey level or so, no gain at all


def exposure_gain(reference: np.ndarray, image: np.ndarray, valid: np.ndarray, step: int = 4,
                  rounds: int = 3) -> np.ndarray | None:
    """The coefficients ``(c0, c1, c2)`` of the gain that brings ``image`` to ``reference``'s
    brightness, fitted by least squares where ``valid`` (every ``step``-th pixel); None where
    there is too little to fit or the two are as bright (every coefficient below :data:`FLAT`)."""
    h, w = valid.shape
    rows, cols = np.mgrid[0:h:step, 0:w:step]
    ref = reference[::step, ::step].astype(np.float32)
    img = image[::step, ::step].astype(np.float32)
    if ref.ndim == 3:
        ref, img = ref.mean(axis=2), img.mean(axis=2)
    keep = valid[::step, ::step] & (ref > 16) & (img > 16) & (ref < 250) & (img < 250)
    if keep.sum() < 50:
        return None
    u, v = cols[keep] / max(w - 1, 1), rows[keep] / max(h - 1, 1)
    y = np.log(ref[keep]) - np.log(img[keep])
    A = np.column_stack([np.ones_like(u), u, v])
    use = np.ones(len(y), bool)
    for _ in range(rounds):
        coef, *_ = np.linalg.lstsq(A[use], y[use], rcond=None)
        r = np.abs(y - A @ coef)
        use = r <= max(np.quantile(r, 0.7), 0.01)
    if np.all(np.abs(coef) < FLAT):
        return None
    return coef


def gain_image(coef: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The gain ``exp(c0 + c1 u + c2 v)`` at every pixel of an image of ``shape`` (h, w), float32."""
    h, w = shape
    uu, vv = np.meshgrid(np.linspace(0, 1, w, dtype=np.float32), np.linspace(0, 1, h, dtype=np.float32))
    return np.exp(np.float32(coef[0]) + np.float32(coef[1]) * uu + np.float32(coef[2]) * vv)


def match_exposure(reference: np.ndarray, image: np.ndarray, valid: np.ndarray, step: int = 4,
                   rounds: int = 3) -> np.ndarray:
    """``image`` (RGB uint8) with the smooth gain that brings it to ``reference``'s brightness
    (:func:`exposure_gain`). An image already as bright as the reference comes back unchanged."""
    coef = exposure_gain(reference, image, valid, step, rounds)
    if coef is None:
        return image
    gain = gain_image(coef, valid.shape)
    return np.clip(image.astype(np.float32) * gain[:, :, None], 0, 255).astype(np.uint8)
