"""A flat thing's footprint from its edges (vsl.perception.edges), on rectified views drawn at
eight times the canvas' resolution: a card with a border near the table's colour, a shadow cast
beside it, and the changed region thresholded as vsl.perception.change does."""

import math

import cv2
import numpy as np
import pytest

from vsl.camera.rectification import Canvas
from vsl.perception.edges import edge_footprint
from vsl.perception.footprints import face_footprint
from vsl.perception.view import TopView

CANVAS = Canvas(-0.1, -0.1, 0.1, 0.1, 0.001)
FINE = 8  # drawn at this many times the canvas' resolution
TABLE = (200, 175, 140)


def _corners(centre, yaw, size):
    c, s = math.cos(yaw), math.sin(yaw)
    half = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * np.array(size) / 2
    return half @ np.array([[c, s], [-s, c]]) + centre


def _fine(xy):
    """Table metres to the fine drawing's pixels."""
    px = CANVAS.table_to_canvas(np.asarray(xy, float))
    return np.round(((px + 0.5) * FINE - 0.5) * 16).astype(np.int32)  # 4 bits of sub-pixel


def _draw(img, xy, colour):
    cv2.fillConvexPoly(img, _fine(xy), colour, cv2.LINE_AA, shift=4)


def _views(rng, centre, yaw, card, border, shadow=True, border_m=0.0025):
    """The pre and post views of a card 75 x 55 mm put down at ``centre`` turned ``yaw``: ``card``
    its print's colour, ``border`` that of its border (``border_m`` wide); the table noisy and lit
    unevenly."""
    h, w = CANVAS.height * FINE, CANVAS.width * FINE
    table = np.empty((h, w, 3), np.float32)
    table[:] = TABLE
    yy = np.linspace(-1, 1, h)[:, None, None]
    table *= 1 + 0.06 * yy  # uneven light
    post = table.copy()
    if shadow:
        mask = np.zeros((h, w), np.float32)
        _draw(mask, _corners(centre + np.array([0.003, -0.0035]), yaw, (0.075, 0.055)), 1.0)
        mask = cv2.GaussianBlur(mask, (0, 0), 1.5 * FINE)
        post *= 1 - 0.35 * mask[:, :, None]
    _draw(post, _corners(centre, yaw, (0.075, 0.055)), border)
    _draw(post, _corners(centre, yaw, (0.075 - 2 * border_m, 0.055 - 2 * border_m)), card)
    out = []
    for img in (table, post):
        small = cv2.resize(img, (CANVAS.width, CANVAS.height), interpolation=cv2.INTER_AREA)
        small = cv2.GaussianBlur(small, (0, 0), 0.6) + rng.normal(0, 2.0, small.shape)
        out.append(TopView(np.clip(small, 0, 255).astype(np.uint8), None, CANVAS, None))
    return out


def _region(pre, post):
    """The changed region as vsl.perception.change finds it: the largest channel's difference
    above 40 grey levels, cleaned."""
    d = cv2.absdiff(cv2.GaussianBlur(pre.rgb, (0, 0), 1.0), cv2.GaussianBlur(post.rgb, (0, 0), 1.0)).max(axis=2)
    m = cv2.morphologyEx((d > 40).astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    return m.astype(bool)


def _errors(f, centre, yaw):
    mm = 1000 * float(np.linalg.norm(f.centre - centre))
    deg = math.degrees(abs(math.remainder(f.yaw - yaw, math.pi)))
    return mm, deg


@pytest.mark.parametrize("yaw_deg", [8.0, 23.0, 61.0, 117.0])
def test_a_cards_border_near_the_tables_colour_and_its_shadow_do_not_move_its_centre(yaw_deg):
    rng = np.random.default_rng(int(yaw_deg))
    centre, yaw = np.array([0.0123, -0.0071]), math.radians(yaw_deg)
    pre, post = _views(rng, centre, yaw, card=(110, 200, 110), border=(236, 196, 150))
    region = face_footprint(post, _region(pre, post), 0.0)
    refined = edge_footprint(region, post, pre, post)
    region_mm, _ = _errors(region, centre, yaw)
    mm, deg = _errors(refined, centre, yaw)
    print(f"yaw {yaw_deg}: region {region_mm:.2f} mm off, edges {mm:.2f} mm and {deg:.2f} deg off")
    assert region_mm > 0.6  # what the threshold's region says: the shadow's side grown, the border lost
    assert mm < 0.35 and deg < 0.4


def test_a_contrasting_border_is_the_cards_edge():
    rng = np.random.default_rng(5)
    centre, yaw = np.array([-0.004, 0.009]), math.radians(37.0)
    pre, post = _views(rng, centre, yaw, card=(110, 200, 110), border=(190, 110, 200))
    refined = edge_footprint(face_footprint(post, _region(pre, post), 0.0), post, pre, post)
    mm, deg = _errors(refined, centre, yaw)
    assert mm < 0.35 and deg < 0.4
    assert refined.size == pytest.approx((0.075, 0.055), abs=0.0008)  # the border's outer edge, not the shadow's


@pytest.mark.parametrize("yaw_deg", [12.0, 74.0])
def test_a_border_fainter_than_any_fixed_contrast_is_found_above_the_noise(yaw_deg):
    """A border 6 mm wide 14 grey levels from the table beyond brightness (a grey-green frame on
    a beige table), a strong print within: the step is looked for above the noise of the
    difference outside the card, not above a fixed 20 levels, so every side finds the border
    and the card is its size (with 20 levels every side found the print, 6 mm in)."""
    rng = np.random.default_rng(int(yaw_deg))
    centre, yaw = np.array([0.006, -0.011]), math.radians(yaw_deg)
    pre, post = _views(rng, centre, yaw, card=(200, 60, 160), border=(215, 165, 135), border_m=0.006)
    refined = edge_footprint(face_footprint(post, _region(pre, post), 0.0), post, pre, post)
    mm, deg = _errors(refined, centre, yaw)
    assert mm < 0.35 and deg < 0.4
    assert refined.size == pytest.approx((0.075, 0.055), abs=0.0008)


def test_a_thing_only_darker_than_the_table_keeps_its_region():
    """What differs from the table by its brightness alone cannot be told from a shadow by its
    colour: its rectangle stays the region's."""
    rng = np.random.default_rng(9)
    centre, yaw = np.array([0.002, 0.0]), math.radians(15.0)
    grey = tuple(0.6 * c for c in TABLE)
    pre, post = _views(rng, centre, yaw, card=grey, border=grey, shadow=False)
    region = face_footprint(post, _region(pre, post), 0.0)
    refined = edge_footprint(region, post, pre, post)
    assert np.allclose(refined.centre, region.centre) and refined.yaw == region.yaw


def _outline(base, nadir, height, thickness):
    """The outline on the table plane of a box ``thickness`` thick whose base's corners (canvas px)
    are ``base``, seen by a camera ``height`` above the nadir's pixel: its base's and top's hull,
    as the rectangle of their outermost sides; and its top's corners."""
    top = nadir + (base - nadir) * height / (height - thickness)
    centre = base.mean(axis=0)
    normals = []
    for i in range(4):
        d = base[(i + 1) % 4] - base[i]
        m = np.array([d[1], -d[0]]) / np.linalg.norm(d)
        normals.append(m if np.dot(base[i] - centre, m) > 0 else -m)
    offsets = [max(float(np.dot(m, p - centre)) for p in np.vstack([base, top])) for m in normals]
    corners = [centre + np.linalg.solve(np.array([normals[i - 1], normals[i]]), [offsets[i - 1], offsets[i]])
               for i in range(4)]
    return np.array(corners), top


@pytest.mark.parametrize("thickness", [0.0, 0.0015, 0.004])
def test_how_thick_a_flat_thing_is_from_its_outlines_at_the_pick_and_the_place(thickness):
    """A card seen far from the nadir (its sides 300-450 px from it, the camera 0.6 m high): the
    thinnest thickness whose tops the features' motion takes one onto the other to a tenth of a
    pixel (within 1 mm of the truth, never above it), and the top of a thing that thick found
    within a hundredth of a pixel; a thing thicker than the range tried is not taken for flat."""
    from vsl.perception.edges import RectangleSeen, flat_thickness
    from vsl.perception.similarity import similarity_transform

    nadir, height = np.array([10.0, -20.0]), 0.6
    pick_base = _corners(np.array([380.0, 160.0]), math.radians(20), (55.0, 75.0))
    place_base = _corners(np.array([-330.0, 290.0]), math.radians(113), (55.0, 75.0))
    (pick, pick_top), (place, place_top) = (_outline(b, nadir, height, thickness) for b in (pick_base, place_base))
    motion, _ = similarity_transform(pick_top, place_top)  # the features lie on the top
    seen = RectangleSeen(pick, nadir, height), RectangleSeen(place, nadir, height)
    found = flat_thickness(*seen, motion, 0.01)
    assert found is not None and thickness - 0.001 <= found <= thickness
    assert np.abs(seen[0].top_corners(thickness) - pick_top).max() < 0.01
    assert np.abs(seen[1].top_corners(thickness) - place_top).max() < 0.01
    if thickness:  # the outline is not the top: taken for it, the top would be off by a pixel or more
        assert np.linalg.norm(pick - pick_top, axis=1).max() > 0.9

    thick = [_outline(b, nadir, height, 0.03) for b in (pick_base, place_base)]
    motion, _ = similarity_transform(thick[0][1], thick[1][1])
    assert flat_thickness(RectangleSeen(thick[0][0], nadir, height), RectangleSeen(thick[1][0], nadir, height),
                          motion, 0.01) is None
