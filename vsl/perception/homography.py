"""Normalising and decomposing a matched homography into the pick and place angles (eqs. 4.1–4.5).

For the transform ``T`` found by matching an observation to the world (``T_sift`` in
the paper), eq. 4.1 scales it so that the decomposed projective part has a
vanishing-line vector of unit length::

    alpha = sign(T[3,3]) / sqrt(T[3,1]^2 + T[3,2]^2 + T[3,3]^2)

and eq. 4.2 splits ``alpha T = T_t R_theta R_-phi S_v R_phi P``: ``P`` is the pure
projective part (identity with the last row of ``alpha T``), ``T_A = alpha T P^-1``
the affine remainder, its third column the translation ``t`` and its upper-left 2x2
block ``A = U D V^T`` (eq. 4.3, an SVD). Then ``S_v = diag(D)``, ``R_theta = U V^T``,
``R_phi = V^T``, and the rotation angle is read off ``R_theta``.

The chapter prints eqs. 4.4–4.5 as ``theta = arctan(R(2,2) / R(2,1))``; for a rotation
``[[c, -s], [s, c]]`` that is the complement ``pi/2 - theta`` of the rotation angle,
so here ``theta = atan2(R(2,1), R(1,1))`` (1-based indices), the angle by which the
matched object or context is turned in the world relative to the demonstration,
counter-clockwise seen from above (table coordinates, +y up).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vsl.errors import VslError


@dataclass(frozen=True)
class Decomposition:
    """The parts of eq. 4.2; ``theta`` and ``phi`` in radians."""

    alpha: float
    translation: np.ndarray  # (2,)
    theta: float
    phi: float
    scales: np.ndarray  # (2,), the diagonal of S_v
    projective: np.ndarray  # (3,), the last row of P


def normalise(t: np.ndarray) -> np.ndarray:
    """``alpha T`` of eq. 4.1."""
    t = np.asarray(t, float)
    if t.shape != (3, 3) or not np.all(np.isfinite(t)):
        raise VslError(f"a homography must be a finite 3x3 matrix, got shape {t.shape}")
    norm = math.sqrt(t[2, 0] ** 2 + t[2, 1] ** 2 + t[2, 2] ** 2)
    if norm < 1e-12:
        raise VslError("degenerate homography: its last row is zero")
    sign = 1.0 if t[2, 2] >= 0 else -1.0
    return (sign / norm) * t


def decompose(t: np.ndarray) -> Decomposition:
    """Decompose a homography as in eqs. 4.1–4.3 and return its rotation angle and parts."""
    n = normalise(t)
    alpha = float(n[0, 0] / t[0, 0]) if abs(t[0, 0]) > 1e-12 else float(np.sign(t[2, 2]) or 1.0)
    p = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], n[2]])
    if abs(np.linalg.det(p)) < 1e-12:
        raise VslError("degenerate homography: its projective part is singular")
    ta = n @ np.linalg.inv(p)
    a = ta[:2, :2]
    u, d, vt = np.linalg.svd(a)
    if np.linalg.det(vt) < 0:  # same A, with V a rotation
        u[:, 1], vt[1, :] = -u[:, 1], -vt[1, :]
    if np.linalg.det(u) < 0:  # keep R_theta a rotation; a reflection shows as a negative scale
        u[:, 1] = -u[:, 1]
        d = d * np.array([1.0, -1.0])
    r_theta = u @ vt
    theta = math.atan2(r_theta[1, 0], r_theta[0, 0])
    phi = math.atan2(vt[1, 0], vt[0, 0])
    return Decomposition(alpha, ta[:2, 2].copy(), theta, phi, d, n[2].copy())


def rotation_angle(t: np.ndarray) -> float:
    """``theta`` of eqs. 4.4–4.5 for the transform ``t`` (radians)."""
    return decompose(t).theta


def similarity(theta: float, tx: float, ty: float, scale: float = 1.0) -> np.ndarray:
    c, s = scale * math.cos(theta), scale * math.sin(theta)
    return np.array([[c, -s, tx], [s, c, ty], [0.0, 0.0, 1.0]])


def apply(t: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 3x3 transform to (N, 2) or (2,) points."""
    p = np.asarray(points, float)
    single = p.ndim == 1
    p = np.atleast_2d(p)
    q = np.column_stack([p, np.ones(len(p))]) @ np.asarray(t, float).T
    out = q[:, :2] / q[:, 2:3]
    return out[0] if single else out
