"""The least-squares similarity between two sets of matched points (Umeyama): its scale, the
scale's standard error and its angle. A flat top's features moved from one height to another
are scaled about the nadir; how well the scale is known says how well the height is."""

from __future__ import annotations

import math

import numpy as np


def similarity_scale(a: np.ndarray, b: np.ndarray) -> float:
    """The scale of the least-squares similarity taking points ``a`` to ``b`` (Umeyama)."""
    a0, b0 = a - a.mean(0), b - b.mean(0)
    d = np.linalg.svd(b0.T @ a0 / len(a), compute_uv=False)
    var = float((a0 ** 2).sum(1).mean())
    return float(d.sum() / var) if var > 0 else 1.0


def similarity_scale_error(a: np.ndarray, b: np.ndarray) -> float:
    """The standard error of :func:`similarity_scale`, from how far the points miss the fitted
    similarity (few pairs, close together, or matched loosely: a large error)."""
    n = len(a)
    a0, b0 = a - a.mean(0), b - b.mean(0)
    var = float((a0 ** 2).sum())
    if n <= 2 or var <= 0:
        return float("inf")
    s, turn = similarity_scale(a, b), similarity_turn(a, b)
    c, si = math.cos(turn), math.sin(turn)
    fitted = s * a0 @ np.array([[c, si], [-si, c]])
    sigma2 = float(((b0 - fitted) ** 2).sum()) / (2 * n - 4)  # per coordinate; four numbers were fitted
    return math.sqrt(sigma2 / var)


def similarity_transform(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, float]:
    """The least-squares similarity taking points ``a`` to ``b``: (2, 3), ``b = m[:, :2] a + m[:, 2]``,
    and its scale."""
    a0, b0 = a - a.mean(0), b - b.mean(0)
    var = float((a0 ** 2).sum())
    c, s = float(np.sum(a0 * b0)) / var, float(np.sum(a0[:, 0] * b0[:, 1] - a0[:, 1] * b0[:, 0])) / var
    r = np.array([[c, -s], [s, c]])
    return np.column_stack([r, b.mean(0) - r @ a.mean(0)]), math.hypot(c, s)


def similarity_turn(a: np.ndarray, b: np.ndarray) -> float:
    """The angle of the least-squares similarity taking points ``a`` to ``b`` (radians)."""
    a0, b0 = a - a.mean(0), b - b.mean(0)
    return math.atan2(float(np.sum(a0[:, 0] * b0[:, 1] - a0[:, 1] * b0[:, 0])), float(np.sum(a0 * b0)))


__all__ = ["similarity_scale", "similarity_scale_error", "similarity_transform", "similarity_turn"]
