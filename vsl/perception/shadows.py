"""What a shadow changes and what it does not: the table's brightness, not its colour.

A thing put down casts a shadow beside it, and a thing picked up takes its shadow away; the
pre/post difference passes its threshold there too. :func:`beyond_brightness` is how much two
colours differ once the best change of brightness is taken out: a shadow's table differs from
the table by nothing, a thing as much as its colour does. (A thing's side face of the table's
colour, seen in its own shade, differs from the table by its brightness alone as well: what
differs by brightness alone is not, on its own, a shadow.)
"""

from __future__ import annotations

import numpy as np

SHADOW_GAIN = (0.5, 2.0)  # a shadow darkens the table to no less than half (and lifting one, to twice)


def gain(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The change of brightness ``g`` that brings colours ``a`` (..., 3) closest to ``b``
    (least squares), within :data:`SHADOW_GAIN`."""
    return np.clip((a * b).sum(axis=-1) / np.maximum((a * a).sum(axis=-1), 1.0), *SHADOW_GAIN)


def beyond_brightness(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How much colours ``a`` and ``b`` (..., 3) differ beyond a change of brightness: the
    largest channel of ``b - g a``, ``g`` their :func:`gain`."""
    return np.abs(b - gain(a, b)[..., None] * a).max(axis=-1)


__all__ = ["SHADOW_GAIN", "beyond_brightness", "gain"]
