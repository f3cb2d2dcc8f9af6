"""How thick a thing is from how its outline changes between pick and place (vsl.perception.outline),
on regions drawn from the camera's geometry: a box of known thickness seen from a known nadir,
its top's features moved as the box was."""

import math
from types import SimpleNamespace

import cv2
import numpy as np
import pytest

from vsl.perception.outline import outline_thickness

H = 0.9  # the camera's height (m)
ORIGIN = np.array([-0.4, -0.3])  # the canvas' corner; a pixel a millimetre


def _view():
    nadir = np.array([0.0, 0.0])
    return SimpleNamespace(camera=SimpleNamespace(nadir=nadir, height=H),
                           to_pixels=lambda xy: (np.asarray(xy, float) - ORIGIN) / 0.001)


def _box(centre, yaw, size=(0.06, 0.04)):
    c, s = math.cos(yaw), math.sin(yaw)
    half = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array(size) / 2
    return half @ np.array([[c, s], [-s, c]]) + centre


def _seen(view, points, height):
    """Where points at ``height`` are seen on the table plane."""
    return view.camera.nadir + (points - view.camera.nadir) * H / (H - height)


def _region(view, base, t):
    """The canvas region a box ``t`` thick on the table shows: its base and its top, and the side between."""
    pts = np.vstack([base, _seen(view, base, t)])
    hull = np.round(cv2.convexHull(view.to_pixels(pts).astype(np.float32))).astype(np.int32)
    mask = np.zeros((600, 800), np.uint8)
    cv2.fillConvexPoly(mask, hull, 1)
    return mask > 0


def _features(rng, centre, yaw, n=30, size=(0.05, 0.03)):
    """Points printed on the box's top, where they are on the table (x, y) at a pose."""
    local = rng.uniform(-0.5, 0.5, (n, 2)) * np.array(size)
    c, s = math.cos(yaw), math.sin(yaw)
    return local @ np.array([[c, s], [-s, c]]) + centre


@pytest.mark.parametrize("t", [0.0, 0.012, 0.03, 0.05])
def test_the_thickness_whose_outlines_agree_is_the_box_s(t):
    view = _view()
    rng = np.random.default_rng(1)
    pick, place = (np.array([0.28, 0.15]), 0.35), (np.array([-0.25, 0.17]), 1.9)  # the side faces another way
    masks = [_region(view, _box(*end), t) for end in (pick, place)]
    seed = np.random.default_rng(2)
    local = [_features(np.random.default_rng(3), *end) for end in (pick, place)]  # the same points, moved
    pairs = tuple(_seen(view, pts, t) + seed.normal(0, 0.0002, pts.shape) for pts in local)
    fit = outline_thickness(view, view, masks[0], masks[1], pairs, 0.25)
    assert fit is not None
    assert fit.low - 0.001 <= t <= fit.high + 0.001, fit  # the range that agrees as well holds the truth
    assert abs(fit.thickness - t) <= 0.004, fit
    assert fit.high - fit.low <= 0.016, fit  # and says it to 8 mm either way
    if t == 0.0:
        assert fit.low == 0.0  # flat explains it as well as anything: flat
    else:
        assert fit.low > 0.0  # a box, not a card


def test_regions_that_overlap_or_features_too_few_are_not_compared():
    view = _view()
    rng = np.random.default_rng(4)
    a = _region(view, _box(np.array([0.1, 0.1]), 0.0), 0.02)
    b = _region(view, _box(np.array([0.11, 0.1]), 0.0), 0.02)  # moved less than its own width
    pts = _features(rng, np.array([0.1, 0.1]), 0.0)
    assert outline_thickness(view, view, a, b, (pts, pts + [0.01, 0.0]), 0.25) is None
    far = _region(view, _box(np.array([-0.1, 0.1]), 0.0), 0.02)
    assert outline_thickness(view, view, a, far, (pts[:4], pts[:4] - [0.2, 0.0]), 0.25) is None


def test_a_region_that_holds_more_than_the_thing_says_nothing_of_its_thickness():
    # The place's region grown by a rim (a shadow, the edge of what it stands on) is explained best
    # by a thicker thing: grown 2 px all round, a 30 mm box fits 40 mm with 4.2 px left unexplained.
    # The tall tower's top cube, put on the tower, fitted 78 mm so (it is 45 mm) and the robot's
    # fingers closed above it. A fit that leaves more than 3 px unexplained is no evidence.
    view = _view()
    t = 0.03
    pick, place = (np.array([0.28, 0.15]), 0.35), (np.array([-0.25, 0.17]), 1.9)
    masks = [_region(view, _box(*end), t) for end in (pick, place)]
    seed = np.random.default_rng(2)
    local = [_features(np.random.default_rng(3), *end) for end in (pick, place)]
    pairs = tuple(_seen(view, pts, t) + seed.normal(0, 0.0002, pts.shape) for pts in local)
    rimmed = cv2.dilate(masks[1].astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
    assert outline_thickness(view, view, masks[0], rimmed, pairs, 0.25) is None
    slight = cv2.dilate(masks[1].astype(np.uint8), np.ones((3, 3), np.uint8)) > 0  # a pixel's rim still tells
    fit = outline_thickness(view, view, masks[0], slight, pairs, 0.25)
    assert fit is not None and fit.low <= t <= fit.high and fit.mismatch < 3.0, fit
