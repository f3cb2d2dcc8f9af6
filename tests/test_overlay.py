"""Pictures of learned operations, matches and failures: layout, marks where they belong, determinism."""

import cv2
import numpy as np
import pytest

from vsl.pictures import drawing as dr
from vsl.pictures import overlay as ov
from vsl.perception.change import Change, Region
from vsl.cli.main import main
from vsl.learning.demonstration import load_demonstration
from vsl.perception.homography import apply, similarity
from vsl.io import read_rgb, write_png
from vsl.learning.task import learn
from vsl.perception.candidates import Candidate
from vsl.perception.matching import Match, find_best_match


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    out = tmp_path_factory.mktemp("overlay") / "hanoi"
    assert main(["demo", "tower-of-hanoi", "--out", str(out), "--resolution", "640x480"]) == 0
    return learn(load_demonstration(out))


@pytest.fixture(scope="module")
def op1(learned):
    op = learned.operations[0]
    return op, ov.post_view(learned, op), ov.operation_overlay(op, ov.post_view(learned, op))


@pytest.fixture(scope="module")
def pick_match(learned):
    world = learned.views[3]
    obs = learned.operations[0].pre_observation
    return obs, world, find_best_match(world, obs)


def at(image, origin, pixel):
    x, y = (int(round(v)) for v in pixel)
    return image[origin[1] + y, origin[0] + x]


def near_colour(image, colour, tol=40):
    return np.all(np.abs(image.astype(int) - np.array(colour)) <= tol, axis=-1)


# ----------------------------------------------------------------------------- operation

def test_operation_overlay_has_three_panels_side_by_side(learned, op1):
    op, _, img = op1
    h, w = op.pre_observation.view.rgb.shape[:2]
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    assert 3 * w < img.shape[1] <= 3 * w + 0.05 * w  # three views and two thin gaps
    assert img.shape[0] > h  # plus a title bar and captions
    for k in range(3):
        x0, y0 = ov.operation_panel_origin(op, img, k)
        assert x0 + w <= img.shape[1] and y0 + h == img.shape[0]
    # panel (a) is the pre-action view wherever nothing is drawn: the top-left fiducial corner
    x0, y0 = ov.operation_panel_origin(op, img, 0)
    assert np.array_equal(img[y0:y0 + 10, x0:x0 + 10], op.pre_observation.view.rgb[:10, :10])
    # the title bar is dark with light text
    assert img[:5].max() <= 40 and img[: y0 // 3].max() > 200


def test_pick_and_place_crosses_sit_on_the_points(op1):
    op, post, img = op1
    pre = op.pre_observation.view
    a = ov.operation_panel_origin(op, img, 0)
    b = ov.operation_panel_origin(op, img, 1)
    pick_px = ov.seen_pixels(pre, op.pick.centre, op.pick.top)
    place_px = ov.seen_pixels(post, op.place.centre, op.place.top)
    assert tuple(at(img, a, pick_px)) == ov.PICK_COLOUR
    assert tuple(at(img, b, place_px)) == ov.PLACE_COLOUR
    # the cross's arms reach out along the diagonals
    for d in (-5, 5):
        assert tuple(at(img, a, pick_px + [d, d])) == ov.PICK_COLOUR
        assert tuple(at(img, a, pick_px + [d, -d])) == ov.PICK_COLOUR
    # the object's top is seen away from its true position (the camera is tilted), and the
    # cross follows what is seen
    assert np.linalg.norm(pick_px - pre.to_pixels(op.pick.centre)) > 5


def test_footprint_and_frame_are_drawn_in_panel_a(op1):
    op, _, img = op1
    pre = op.pre_observation.view
    h, w = pre.rgb.shape[:2]
    x0, y0 = ov.operation_panel_origin(op, img, 0)
    panel = img[y0:y0 + h, x0:x0 + w]
    changed = np.any(panel != pre.rgb, axis=2)
    # the footprint's corners are outlined in the pick colour
    for corner in ov.seen_pixels(pre, op.pick.polygon, op.pick.top):
        c, r = np.round(corner).astype(int)
        window = panel[r - 2:r + 3, c - 2:c + 3]
        assert near_colour(window, ov.PICK_COLOUR, 60).any()
    # the dashed frame: its edge is drawn in places and not in others
    corners = ov.seen_pixels(pre, ov.frame_corners(op.pre_observation.anchor, op.pre_observation.frame),
                             op.pick.top)
    left = np.round(corners[[0, 3], 0].mean()).astype(int)
    rows = np.arange(int(corners[:, 1].min()) + 3, int(corners[:, 1].max()) - 3)
    on_edge = near_colour(panel[rows, left], ov.FRAME_COLOUR, 40)
    assert 0.3 < on_edge.mean() < 0.9
    assert changed.sum() < 0.1 * h * w  # marks, not a repaint


def test_change_panel_shows_the_mask_white_and_the_regions_tinted(op1):
    op, _, img = op1
    h, w = op.change.mask.shape
    x0, y0 = ov.operation_panel_origin(op, img, 2)
    panel = img[y0:y0 + h, x0:x0 + w]
    mask = op.change.mask
    assert mask.any()
    white = np.all(panel == 255, axis=2)
    assert white[mask].mean() > 0.99
    near = cv2.dilate(mask.astype(np.uint8), np.ones((41, 41), np.uint8)) > 0
    assert panel[~near].max() == 0  # black away from the changes
    ring_pick = (cv2.dilate(op.pick_region.mask.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0) & ~mask
    ring_place = (cv2.dilate(op.place_region.mask.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0) & ~mask
    red = panel[ring_pick].astype(int)
    blue = panel[ring_place].astype(int)
    assert (red[:, 0] > red[:, 2] + 40).mean() > 0.8
    assert (blue[:, 2] > blue[:, 0] + 40).mean() > 0.8


def test_object_matches_are_joined_across_panels(op1):
    op, post, img = op1
    assert len(op.object_matches[0]) >= 3
    h, w = op.pre_observation.view.rgb.shape[:2]
    x_gap = ov.operation_panel_origin(op, img, 1)[0] - 1  # a separator column between (a) and (b)
    _, y0 = ov.operation_panel_origin(op, img, 0)
    column = img[y0:, x_gap].astype(int)
    separator = np.all(column == 255, axis=1)
    assert (~separator).sum() >= 3  # the lines cross the gap


def test_operation_overlay_without_post_view_and_determinism(learned, op1):
    op, post, img = op1
    assert post is learned.views[1]
    again = ov.operation_overlay(op, post)
    assert np.array_equal(img, again)
    alone = ov.operation_overlay(op)
    assert alone.shape == img.shape and alone.dtype == np.uint8
    assert not np.array_equal(alone, img)


def test_operation_overlay_is_legible_at_a_finer_canvas(op1):
    # font and line sizes follow the canvas: a double-size image has a taller title bar
    op, _, img = op1
    assert dr.font_px(1040) >= 2 * dr.font_px(520) - 1
    assert dr.line_width(1040) == 2 * dr.line_width(520)


# --------------------------------------------------------------------------------- match

def test_match_overlay_marks_the_match_point_in_the_world(pick_match):
    obs, world, match = pick_match
    img = ov.match_overlay(obs, world, match, "operation 1: the object to pick")
    h, w = world.rgb.shape[:2]
    assert img.dtype == np.uint8 and img.shape[2] == 3
    assert img.shape[1] > w and img.shape[0] > h
    origin = ov.match_world_origin(world, img)
    assert tuple(at(img, origin, ov.seen_pixels(world, match.point))) == ov.PICK_COLOUR
    # the frame mapped into the world is outlined in green at its corners
    t = match.candidate.transform
    corners = ov.seen_pixels(world, apply(t, ov.frame_corners(obs.anchor, match.frame)),
                             world.height_at(match.point))
    for c, r in np.round(corners).astype(int):
        window = img[origin[1] + r - 2:origin[1] + r + 3, origin[0] + c - 2:origin[0] + c + 3]
        assert near_colour(window, ov.MATCH_COLOUR, 50).any()
    # match lines leave the world's left edge towards the patch
    assert len(match.candidate.pairs[0]) > 0
    left_of_world = img[origin[1]:, origin[0] - 1].astype(int)
    assert (~np.all(left_of_world == 255, axis=1)).sum() >= 3
    assert np.array_equal(img, ov.match_overlay(obs, world, match, "operation 1: the object to pick"))


def test_match_overlay_shows_other_candidates_and_template_matches(pick_match):
    obs, world, match = pick_match
    other = Candidate(similarity(0.0, 0.0, -0.15), 7, 7.0, "sift")  # a look-alike 15 cm in front of the object
    other_point = obs.anchor + [0.0, -0.15]
    m2 = Match(match.candidate, match.point, match.theta, match.frame, (match.candidate, other),
               match.frame_scores)
    img = ov.match_overlay(obs, world, m2)
    origin = ov.match_world_origin(world, img)
    q = ov.seen_pixels(world, other_point)
    c, r = np.round(q).astype(int) + origin
    window = img[r - 9:r + 10, c - 9:c + 10]
    assert near_colour(window, ov.CANDIDATE_COLOUR, 12).sum() >= 10
    # a template match has no feature pairs: no lines, and a score in the caption instead of inliers
    tpl = Candidate(match.candidate.transform, 0, 0.87, "template")
    m3 = Match(tpl, match.point, match.theta, match.frame, (tpl,), ())
    img3 = ov.match_overlay(obs, world, m3)
    assert tuple(at(img3, ov.match_world_origin(world, img3), ov.seen_pixels(world, match.point))) == ov.PICK_COLOUR


def test_place_match_uses_the_place_colour(learned):
    world = learned.views[3]
    obs = learned.operations[1].post_observation
    m = find_best_match(world, obs)
    img = ov.match_overlay(obs, world, m)
    assert tuple(at(img, ov.match_world_origin(world, img), ov.seen_pixels(world, m.point))) == ov.PLACE_COLOUR


# ------------------------------------------------------------------------------- failure

def fake_change(shape, boxes, canvas_view):
    mask = np.zeros(shape, bool)
    regions = []
    for x0, y0, x1, y1 in boxes:
        m = np.zeros(shape, bool)
        m[y0:y1, x0:x1] = True
        mask |= m
        centre = canvas_view.to_table(np.array([(x0 + x1) / 2, (y0 + y1) / 2]))
        regions.append(Region(m, float(m.sum()) * 1e-6, centre, 0.0))
    return Change(mask, mask.astype(np.uint8) * 255, tuple(regions))


def test_failure_overlay_outlines_and_numbers_every_region(learned):
    pre, post = learned.views[0], learned.views[1]
    h, w = pre.rgb.shape[:2]
    boxes = [(100, 150, 180, 230), (400, 300, 470, 360)]
    change = fake_change((h, w), boxes, pre)
    img = ov.failure_overlay(pre, post, change, "operation 3: more than one object moved (2 changed regions); "
                             "demonstrate one object per operation")
    assert img.dtype == np.uint8 and img.shape[2] == 3
    assert 3 * w < img.shape[1] <= 3 * w + 0.05 * w
    y0 = img.shape[0] - h
    gap = (img.shape[1] - 3 * w) // 2
    for k in range(3):
        panel = img[y0:, k * (w + gap):k * (w + gap) + w]
        for i, (x0, r0, x1, r1) in enumerate(boxes):
            ring = np.zeros((h, w), bool)
            ring[r0 - 5:r1 + 5, x0 - 5:x1 + 5] = True
            ring[r0:r1, x0:x1] = False
            assert near_colour(panel[ring], ov.REGION_PALETTE[i], 30).mean() > 0.2, (k, i)
            # the number sits above the region, in the region's colour
            label = panel[max(0, r0 - 60):r0 - 3, x0:x1]
            assert near_colour(label, ov.REGION_PALETTE[i], 40).sum() >= 5, (k, i)
    # the change panel's mask stays white inside the regions
    panel = img[y0:, 2 * (w + gap):2 * (w + gap) + w]
    assert np.all(panel[160:220, 110:170] == 255)
    # the message is in the title bar, reddish text on black
    bar = img[: y0 // 3].astype(int)
    assert ((bar[..., 0] > 200) & (bar[..., 1] < 160)).any()


def test_failure_overlay_when_nothing_moved(learned):
    pre = learned.views[0]
    change = fake_change(pre.rgb.shape[:2], [], pre)
    img = ov.failure_overlay(pre, pre, change, "operation 1: nothing moved")
    assert img.shape[1] > 3 * pre.rgb.shape[1]
    img2 = ov.failure_overlay(pre, pre, None, "operation 1: nothing moved")
    assert img2.shape == img.shape


# --------------------------------------------------------------------------------- strip

def test_strip_scales_to_one_height_and_sums_widths():
    images = [np.full((100, 200, 3), 80, np.uint8), np.full((50, 50), 200, np.uint8),
              np.full((480, 640, 3), 30, np.uint8)]
    s = dr.strip(images, height=120)
    assert s.dtype == np.uint8 and s.shape == (120, 240 + 120 + 160 + 2 * 4, 3)
    assert np.all(s[:, :240] == 80) and np.all(s[:, 244:364] == 200) and np.all(s[:, 368:] == 30)
    assert np.all(s[:, 240:244] == 255)  # the separator
    c = dr.strip(images, height=120, captions=["before", "grey", "after 90°"])
    assert c.shape[1] == s.shape[1] and c.shape[0] > 120
    assert np.array_equal(c[:120], s)
    assert c[120:].max() > 200  # caption text
    with pytest.raises(ValueError):
        dr.strip([])
    with pytest.raises(ValueError):
        dr.strip(images, captions=["one"])


def test_strip_of_overlays_writes_a_png(learned, op1, tmp_path):
    op, post, img = op1
    s = dr.strip([learned.views[0].rgb, img], height=200, captions=["demonstration start", op.name])
    write_png(tmp_path / "strip.png", s)
    assert np.array_equal(read_rgb(tmp_path / "strip.png"), s)


# ------------------------------------------------------------------------------- helpers

def test_text_helpers_draw_degree_and_theta():
    assert dr.text_width("12.5°", 20) > dr.text_width("12.5", 20)
    assert dr.text_width("θ", 20) > 0
    img = np.zeros((40, 200, 3), np.uint8)
    end = dr.put_text(img, "θ 12.5°", (5, 30), 20, (255, 255, 255))
    assert end == 5 + dr.text_width("θ 12.5°", 20)
    assert img[:, :25].max() > 200  # the theta glyph is drawn
    lines = dr.wrap_text("a long message that does not fit on one line at all", 20, 200)
    assert len(lines) > 1 and all(dr.text_width(line, 20) <= 200 for line in lines)


def test_dashed_polygon_and_cross_helpers():
    img = np.zeros((100, 100, 3), np.uint8)
    dr.draw_dashed_rect(img, (10, 10), (90, 90), (255, 255, 255), 1)
    top = img[10, 15:85, 0] > 128
    assert 0.3 < top.mean() < 0.9  # dashes and gaps
    assert img[50, 50].max() == 0
    dr.draw_cross(img, np.array([50.0, 50.0]), (255, 0, 0))
    assert tuple(img[50, 50]) == (255, 0, 0)
    dr.draw_arrow(img, np.array([20.0, 70.0]), np.array([80.0, 70.0]), (0, 255, 0))
    assert (img[70, 25:75, 1] > 200).mean() > 0.9
