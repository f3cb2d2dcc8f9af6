"""How a demonstrated object turned: agreeing features counted once per spot
(vsl.perception.candidates.one_point_consensus), the turns a top's outline allows
(vsl.perception.moved.outline_fit), and the pixels choosing among those (moved_look)."""

from __future__ import annotations

import math

import cv2
import numpy as np

from vsl.perception.candidates import distinct_matches, one_point_consensus
from vsl.perception.moved import moved_look, outline_fit


def _turned(points: np.ndarray, deg: float, shift=(0.0, 0.0)) -> np.ndarray:
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return points @ np.array([[c, s], [-s, c]]) + np.asarray(shift)


def test_features_at_one_spot_agree_once():
    """Three spots, each with two keypoints (SIFT's one per orientation), agree on a turn; seven
    other matches agree on nothing. The consensus is of three, not six."""
    rng = np.random.default_rng(3)
    spots = rng.uniform(-0.02, 0.02, (3, 2))
    src = np.repeat(spots, 2, axis=0)
    dst = _turned(src, 75.0, (0.2, 0.1))
    src_angle = rng.uniform(-math.pi, math.pi, 6)
    dst_angle = src_angle + math.radians(75.0)
    noise_src, noise_dst = rng.uniform(-0.02, 0.02, (7, 2)), rng.uniform(0.18, 0.22, (7, 2))
    t, inl = one_point_consensus(np.vstack([src, noise_src]), np.r_[src_angle, rng.uniform(-3, 3, 7)],
                                 np.vstack([dst, noise_dst]), np.r_[dst_angle, rng.uniform(-3, 3, 7)],
                                 0.004, math.radians(15.0))
    assert t is not None
    assert inl.sum() == 3
    assert abs(math.degrees(math.atan2(t[1, 0], t[0, 0])) - 75.0) < 1.0
    # spots farther apart than the radius all count
    assert distinct_matches(src[::2], dst[::2], 0.001).sum() == 3


def _mask(polygon_mm: np.ndarray, deg: float, centre=(110, 110), size=220) -> np.ndarray:
    img = np.zeros((size, size), np.uint8)
    # canvas rows run down while the table's y runs up: a turn counter-clockwise on the table
    pts = _turned(polygon_mm, deg) * np.array([1.0, -1.0]) + np.asarray(centre)
    cv2.fillPoly(img, [np.round(pts * 16).astype(np.int32)], 1, cv2.LINE_8, shift=4)
    return img > 0


L_SHAPE = np.array([[-13, -13], [18, -13], [18, 4], [4, 4], [4, 18], [-13, 18]], float)
BAR = np.array([[-24, -10], [24, -10], [24, 10], [-24, 10]], float)
SQUARE = np.array([[-15, -15], [15, -15], [15, 15], [-15, 15]], float)


def _allowed(fit: np.ndarray, margin: float = 0.1) -> list[int]:
    return [int(a) for a in np.flatnonzero(fit >= fit.max() - margin)]


def _near(turns: list[int], centres: list[float], within: float) -> bool:
    return all(min(abs((a - c + 180) % 360 - 180) for c in centres) <= within for a in turns)


def test_an_outline_says_which_turns_are_possible():
    """An L fits its place at one turn; a bar at two, half a turn apart; a square at four."""
    for shape, truth, centres in ((L_SHAPE, -53.0, [-53.0]), (BAR, 20.0, [20.0, 200.0]),
                                  (SQUARE, 33.0, [33.0, 123.0, 213.0, 303.0])):
        fit = outline_fit(_mask(shape, 10.0, (60, 70)), _mask(shape, 10.0 + truth, (150, 140)))
        assert abs((int(np.argmax(fit)) - truth) % (360 / len(centres))) <= 2 or \
            abs((int(np.argmax(fit)) - truth) % (360 / len(centres)) - 360 / len(centres)) <= 2
        assert min(fit[int(round(c)) % 360] for c in centres) > 0.9  # each alternative fits as well
        allowed = _allowed(fit)
        assert _near(allowed, centres, 10.0), (shape.tolist(), allowed)
        assert all(any(abs((a - c + 180) % 360 - 180) <= 2 for a in allowed) for c in centres)
    assert not outline_fit(np.zeros((9, 9), bool), _mask(BAR, 0.0)).any()


def _views(turn: float):
    """An L-shaped top printed with blobs, at (-60, -40) mm turned 10 degrees before and at
    (40, 30) mm turned ``10 + turn`` after, on a plain table: the two views and the two masks."""
    from vsl.camera.rectification import Canvas
    from vsl.perception.view import TopView

    canvas = Canvas(-0.11, -0.11, 0.11, 0.11, 0.001)
    rng = np.random.default_rng(7)
    texture = cv2.GaussianBlur(rng.uniform(0, 255, (64, 64)).astype(np.float32), (0, 0), 2.0)
    texture = np.clip(128 + 5 * (texture - texture.mean()), 0, 255)
    views, masks = [], []
    for deg, centre in ((10.0, (50, 70)), (10.0 + turn, (150, 140))):
        mask = _mask(L_SHAPE, deg, centre)
        m = cv2.getRotationMatrix2D((31.5, 31.5), deg, 1.0)
        m[:, 2] += np.asarray(centre) - 31.5
        printed = cv2.warpAffine(texture, m, (220, 220), flags=cv2.INTER_LINEAR)
        gray = np.full((220, 220), 70.0, np.float32)
        gray[mask] = printed[mask]
        rgb = np.repeat(gray[:, :, None], 3, axis=2).astype(np.uint8)
        views.append(TopView(rgb, None, canvas, None))
        masks.append(mask)
    return views, masks


def test_a_turn_the_outline_rejects_is_the_pixels_turn():
    """Features that agree by chance on a turn 75 degrees off (the L's outline does not fit it)
    give way to the pixels' turn among those the outline allows; a turn that fits stands."""
    from vsl.learning.task import LearnParams
    from vsl.learning.turns import object_turn
    from vsl.perception.footprints import face_footprint

    params = LearnParams()
    (pre, post), (source, target) = _views(-53.0)
    pick, place = face_footprint(pre, source, 0.02), face_footprint(post, target, 0.02)
    for said, want_seen in ((math.radians(-53.0 + 75.0), True), (math.radians(-52.0), False)):
        turned, seen = object_turn(pre, post, (source, target), (source, target), (pick, place), said, params)
        got = math.degrees(turned.yaw - pick.yaw)
        assert abs((got + 53.0 + 180) % 360 - 180) <= 2.5, (math.degrees(said), got)
        assert seen == want_seen


HEXAGON = np.array([[12.5 * math.cos(a), 12.5 * math.sin(a)] for a in np.radians(np.arange(0, 360, 60))])


def test_a_small_outlines_fit_is_uncertain_by_its_perimeter_over_its_area():
    """outline_noise: a pixel off all round changes a face's overlap by about its perimeter over
    its area, 0.08 for a 5 cm square and 0.2 for a 2.5 cm hexagon at a millimetre a pixel. A small
    hexagon seen with ragged edges (each edge pixel in or out at random) fits the turns its sides
    make equal within that, though not always within 0.1 of its best (seen in images: 0.88 at its
    best, under 0.78 at its own turn's equal, mixed-1-007)."""
    from vsl.perception.moved import outline_noise

    square = _mask(np.array([[-25, -25], [25, -25], [25, 25], [-25, 25]], float), 0.0)
    assert 0.06 < outline_noise(square) < 0.1
    small = _mask(HEXAGON, 0.0)
    assert 0.15 < outline_noise(small) < 0.25
    assert outline_noise(np.zeros((5, 5), bool)) == 1.0
    rng = np.random.default_rng(5)

    def ragged(m: np.ndarray) -> np.ndarray:
        u, k = m.astype(np.uint8), np.ones((3, 3), np.uint8)
        out = m.copy()
        out[(u > cv2.erode(u, k)) & (rng.random(m.shape) < 0.5)] = False
        out[(cv2.dilate(u, k) > u) & (rng.random(m.shape) < 0.5)] = True
        return out

    for start, turn in ((3.0, 41.0), (17.0, -23.0), (29.0, 57.0), (44.0, -71.0)):
        source, target = ragged(_mask(HEXAGON, start, (60, 70))), ragged(_mask(HEXAGON, start + turn, (150, 141)))
        fit = outline_fit(source, target)
        at_sides = [fit[int(round(turn + k * 60)) % 360] for k in range(6)]
        assert fit.max() - min(at_sides) <= min(outline_noise(source), outline_noise(target)), (turn, at_sides)
