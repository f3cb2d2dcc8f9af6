"""What a shadow changes and what it does not: the table's brightness, not its colour.

A thing put down casts a shadow beside it, and a thing picked up takes its shadow away. The
pre/post difference passes its threshold there too, so a changed region holds the thing
and a rim of shadow on the side away from the light. Without depth, that rim passes for
a side face. :func:`beyond_brightness` is how much two colours differ once the best change
of brightness is taken out. A shadow's table differs from the table by nothing, and a thing
differs as much as its colour does. :func:`without_shadow` takes the shadow's rim out of a
region.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

SHADOW_GAIN = (0.5, 2.0)  # a shadow darkens the table to no less than half (and lifting one, to twice)


@dataclass(frozen=True)
class ShadowParams:
    colour: float = 20.0  # grey levels beyond brightness: a pixel that differs by less is a shadow's ...
    gain: float = 0.03  # ... where its brightness changed by more than this share ...
    dominance: float = 2.0  # ... and by this many times more than its colour (a pixel half thing, half table, does not)
    max_share: float = 0.3  # a rim taking more of the region than this is the thing (one that is only darker)


def gain(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The change of brightness ``g`` that brings colours ``a`` (..., 3) closest to ``b``
    (least squares), within :data:`SHADOW_GAIN`."""
    return np.clip((a * b).sum(axis=-1) / np.maximum((a * a).sum(axis=-1), 1.0), *SHADOW_GAIN)


def beyond_brightness(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How much colours ``a`` and ``b`` (..., 3) differ beyond a change of brightness: the
    largest channel of ``b - g a``, ``g`` their :func:`gain`."""
    return np.abs(b - gain(a, b)[..., None] * a).max(axis=-1)


def without_shadow(pre_rgb: np.ndarray, post_rgb: np.ndarray, mask: np.ndarray, put: bool,
                   params: ShadowParams | None = None) -> np.ndarray:
    """``mask`` (a changed region of two views' images, ``pre_rgb`` and ``post_rgb``) without the
    shadow on its rim: the pixels whose brightness alone changed, and the way a shadow does,
    where they reach the region's edge. A thing ``put`` there casts one (the post image darker),
    a thing picked took it away (lighter); a border lighter than the table where a thing was put
    is the thing's. Where the rim would take more than ``max_share`` of the region, the region
    is the thing's (a thing only darker than the table) and is kept whole."""
    params = params or ShadowParams()
    rows, cols = np.nonzero(mask)
    if not len(rows):
        return mask
    y0, y1, x0, x1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
    m = mask[y0:y1, x0:x1]
    a, b = (np.asarray(x[y0:y1, x0:x1], np.float32) for x in (pre_rgb, post_rgb))
    g = gain(a, b)
    colour = beyond_brightness(a, b)
    brightness = np.abs(1.0 - g) * np.linalg.norm(a, axis=-1)  # grey levels the change of brightness makes
    shade = m & (colour < params.colour) & (brightness > params.dominance * colour) & \
        ((g < 1.0 - params.gain) if put else (g > 1.0 + params.gain))
    n, labels = cv2.connectedComponents(shade.astype(np.uint8), connectivity=8)
    rim = m & ~(cv2.erode(m.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0)
    touching = np.unique(labels[rim & shade])
    gone = np.isin(labels, touching[touching > 0])
    if gone.sum() > params.max_share * m.sum():
        return mask
    out = mask.copy()
    out[y0:y1, x0:x1] = m & ~gone
    return out


__all__ = ["SHADOW_GAIN", "ShadowParams", "beyond_brightness", "gain", "without_shadow"]
