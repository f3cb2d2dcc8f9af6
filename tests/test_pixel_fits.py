"""Fits to pixels that must not be drawn to the pixel grid or to what an image does not show: a
rectangle's angle from its staircased outline (vsl.perception.footprints.outline_rectangle), and
window search over the part of a world image its camera saw (vsl.perception.candidates.masked_ncc)."""

import math

import cv2
import numpy as np
import pytest

from vsl.perception.candidates import masked_ncc
from vsl.perception.footprints import outline_rectangle


def rasterised(length: float, width: float, deg: float, centre=(100.3, 100.7), size=200, fine=8) -> np.ndarray:
    """A rectangle drawn into pixels (those at least half covered), as a top face's mask is."""
    ys, xs = np.mgrid[0:size * fine, 0:size * fine]
    x, y = (xs + 0.5) / fine - 0.5 - centre[0], (ys + 0.5) / fine - 0.5 - centre[1]
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    inside = ((np.abs(x * c + y * s) <= length / 2) & (np.abs(-x * s + y * c) <= width / 2)).astype(np.float32)
    return cv2.resize(inside, (size, size), interpolation=cv2.INTER_AREA) >= 0.5


def outline(mask: np.ndarray) -> np.ndarray:
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    return np.concatenate([c.reshape(-1, 2) for c in contours]).astype(float)


def angle_error(deg: float, truth: float) -> float:
    return abs((deg - truth + 45.0) % 90.0 - 45.0)  # a rectangle's sides, modulo a quarter turn


# a card (80 x 60 pixels, a millimetre each) turned by less than a pixel over its side: its
# smallest rectangle is the unturned one, the sides' fit within half a pixel over a side
@pytest.mark.parametrize("deg", [0.3, 0.6, 0.9, 1.1, -0.7, 89.2, 45.4])
def test_a_slightly_turned_rectangle_keeps_its_turn(deg):
    pts = outline(rasterised(80, 60, deg))
    smallest = cv2.minAreaRect(pts.astype(np.float32))
    (cx, cy), (w, h), fitted = outline_rectangle(pts, 1.0)
    assert angle_error(fitted, deg) <= math.degrees(math.atan(0.5 / 60))
    if abs(deg) < 1.0:  # (what the smallest rectangle gives it)
        assert angle_error(smallest[2], deg) >= 0.5 * abs(deg)
    assert abs(cx - 100.3) <= 0.5 and abs(cy - 100.7) <= 0.5
    assert sorted((w, h)) == pytest.approx([60.0, 80.0], abs=1.2)  # through boundary pixels, a staircase wide


def test_a_shape_without_straight_sides_keeps_its_smallest_rectangle_roughly():
    disk = np.zeros((200, 200), np.uint8)
    cv2.circle(disk, (100, 100), 40, 1, -1)
    hexagon = np.zeros((200, 200), np.uint8)
    cv2.fillPoly(hexagon, [np.array([[100 + 40 * math.cos(math.radians(a + 7)), 100 + 40 * math.sin(math.radians(a + 7))]
                                     for a in range(0, 360, 60)], np.int32)], 1)
    for mask in (disk, hexagon):
        pts = outline(mask)
        smallest = cv2.minAreaRect(pts.astype(np.float32))
        (cx, cy), (w, h), deg = outline_rectangle(pts, 1.0)
        assert angle_error(deg, smallest[2]) <= 5.0
        assert (cx, cy) == pytest.approx(smallest[0], abs=1.5)
        assert w * h <= 1.1 * smallest[1][0] * smallest[1][1]


def textured(rng, shape=(240, 300)):
    return cv2.GaussianBlur(rng.uniform(0, 255, shape).astype(np.float32), (0, 0), 2.5)


def test_window_search_is_the_correlation_coefficient_where_all_is_seen():
    rng = np.random.default_rng(3)
    image = np.clip(textured(rng) * 3 - 250, 0, 255).astype(np.uint8)
    template = image[60:160, 90:200].copy()
    mask = np.ones(template.shape, np.uint8)
    mask[:30, :40] = 0
    theirs = np.nan_to_num(cv2.matchTemplate(image, template, cv2.TM_CCOEFF_NORMED, mask=mask * 255))
    ours = masked_ncc(image, np.ones(image.shape, bool), template, mask > 0)
    assert np.abs(ours - theirs).max() < 1e-3
    assert np.unravel_index(ours.argmax(), ours.shape) == (60, 90)


def test_window_search_leaves_out_what_the_world_image_does_not_show():
    """A camera held a little elsewhere sees less of the canvas: its unseen corner is black, and a
    template of the table there must still be found where it is, by what both show."""
    rng = np.random.default_rng(4)
    table = np.clip(150 + 0.4 * (textured(rng) - 128), 0, 255)
    cv2.line(table, (60, 40), (60, 200), 30, 6)  # a dark baseline ...
    cv2.line(table, (60, 200), (240, 200), 30, 6)
    world = table.copy()
    valid = np.ones(table.shape, bool)
    valid[np.add.outer(np.arange(240), np.arange(300)) < 150] = False  # ... and a corner the world does not see
    world[~valid] = 0
    template = table[20:220, 40:260].astype(np.uint8)
    mask = np.ones(template.shape, bool)
    world8 = world.astype(np.uint8)
    black = np.nan_to_num(cv2.matchTemplate(world8, template, cv2.TM_CCOEFF_NORMED, mask=mask.astype(np.uint8) * 255))
    assert black[20, 40] < 0.6  # the black corner counted: the place is not found
    ours = masked_ncc(world8, valid, template, mask)
    assert np.unravel_index(ours.argmax(), ours.shape) == (20, 40)
    assert ours[20, 40] > 0.95
    none = masked_ncc(world8, np.zeros(table.shape, bool), template, mask)
    assert not none.any()  # where nothing is seen, nothing is found


class Frame:
    """What :func:`vsl.perception.moved.moved_look` reads of a view: its grey canvas and where it shows."""

    def __init__(self, gray: np.ndarray):
        self.gray = gray.astype(np.uint8)
        self.valid = self.gray > 0


def test_how_a_thing_turned_is_told_by_what_both_images_show():
    """A patterned top turned by 30 degrees, where the image after does not show a third of the
    place it went to (a camera held elsewhere): how it turned is told from the rest."""
    from vsl.perception.moved import moved_look

    rng = np.random.default_rng(5)
    table = np.full((220, 220), 150, np.float32)
    top = np.clip(128 + 1.5 * (textured(rng, (40, 40)) - 128), 1, 255)
    pre = table.copy()
    pre[40:80, 40:80] = top
    turn = cv2.getRotationMatrix2D((19.5, 19.5), 30.0, 1.0)
    turned = cv2.warpAffine(top, turn, (40, 40), flags=cv2.INTER_LINEAR, borderValue=150)
    post = table.copy()
    post[130:170, 130:170] = turned
    post[:, 157:] = 0  # the image after ends here
    source, target = np.zeros((220, 220), bool), np.zeros((220, 220), bool)
    source[40:80, 40:80] = True
    target[130:170, 130:157] = True
    look, how = moved_look(Frame(pre), Frame(post), source, target)
    assert look > 0.9
    assert abs(math.degrees(how) - 30.0) <= 2.0
