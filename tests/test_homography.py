"""Eqs. 4.1–4.5: normalisation and decomposition recover known rotations, scales and translations."""

import math

import numpy as np
import pytest

from vsl.perception.homography import apply, decompose, normalise, rotation_angle, similarity


@pytest.mark.parametrize("theta_deg", [-170, -90, -33, 0, 12.5, 45, 90, 179])
def test_rotation_of_a_similarity(theta_deg):
    t = similarity(math.radians(theta_deg), 0.12, -0.05, 1.0)
    d = decompose(t)
    assert math.degrees(d.theta) == pytest.approx(theta_deg, abs=1e-9)
    np.testing.assert_allclose(d.translation, [0.12, -0.05], atol=1e-12)
    np.testing.assert_allclose(d.scales, [1, 1], atol=1e-12)


def test_normalisation_makes_the_vanishing_line_unit_and_keeps_the_map():
    rng = np.random.default_rng(0)
    t = similarity(0.7, 3, 4, 2.0)
    t[2, :2] = [1e-3, -2e-3]
    t = -7.0 * t  # any scale and sign
    n = normalise(t)
    assert np.linalg.norm(n[2]) == pytest.approx(1.0)
    assert n[2, 2] > 0
    pts = rng.uniform(-5, 5, (10, 2))
    np.testing.assert_allclose(apply(n, pts), apply(t, pts))


def test_decomposition_reassembles_the_homography():
    t = similarity(math.radians(-25), 0.3, 0.1, 1.0) @ np.array([[1.2, 0.1, 0], [0.0, 0.9, 0], [0, 0, 1]])
    t[2, :2] = [0.02, -0.01]
    d = decompose(t)
    c, s = math.cos(d.theta), math.sin(d.theta)
    r = np.array([[c, -s], [s, c]])
    cp, sp = math.cos(d.phi), math.sin(d.phi)
    rphi = np.array([[cp, -sp], [sp, cp]])
    a = r @ rphi.T @ np.diag(d.scales) @ rphi
    ta = np.eye(3)
    ta[:2, :2], ta[:2, 2] = a, d.translation
    p = np.array([[1, 0, 0], [0, 1, 0], d.projective])
    np.testing.assert_allclose(ta @ p, normalise(t), atol=1e-12)


def test_anisotropic_scale_does_not_bias_the_angle():
    t = similarity(math.radians(30), 0, 0) @ np.diag([1.0, 1.0, 1.0])
    t = t @ np.diag([1.1, 1.1, 1.0])
    assert math.degrees(rotation_angle(t)) == pytest.approx(30.0, abs=1e-9)
