"""Tests for vsl.camera.calibration against a synthetic pinhole camera looking at the table."""

from __future__ import annotations

import json
import math
import time

import cv2
import numpy as np
import pytest

from vsl.camera.calibration import Calibration, fit_homography
from vsl.camera.pose import CameraPose, correct_parallax, height_map
from vsl.errors import CalibrationError, VslError
from vsl.camera.rectification import Canvas, rectification_matrix, rectify
from vsl.records import Intrinsics

from tilted_camera import CENTRE, DOWN, ROTATION, TILT, TRANSLATION

INTRINSICS = Intrinsics(fx=1250.0, fy=1250.0, cx=640.0, cy=480.0, width=1280, height=960)
K = INTRINSICS.matrix()
#: True table -> image homography G = K [r1 r2 t].
TABLE_TO_IMAGE = K @ np.column_stack([ROTATION[:, 0], ROTATION[:, 1], TRANSLATION])
TABLE_TO_IMAGE /= TABLE_TO_IMAGE[2, 2]


def project(points3: np.ndarray) -> np.ndarray:
    """Image pixels of 3-D table-frame points (N, 3) through the synthetic camera."""
    cam = np.asarray(points3, dtype=float) @ ROTATION.T + TRANSLATION
    pix = cam @ K.T
    return pix[:, :2] / pix[:, 2:3]


def table_to_image_truth(xy: np.ndarray) -> np.ndarray:
    return project(np.c_[xy, np.zeros(len(xy))])


def table_samples(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform([-0.35, -0.26], [0.35, 0.26], size=(n, 2))


def grid(n: int = 10) -> np.ndarray:
    xs, ys = np.meshgrid(np.linspace(-0.36, 0.36, n), np.linspace(-0.27, 0.27, n))
    return np.c_[xs.ravel(), ys.ravel()]


def plane_depth(z: float) -> np.ndarray:
    """Depth image (metres along the optical axis) of the horizontal plane at height z."""
    u, v = np.meshgrid(np.arange(INTRINSICS.width), np.arange(INTRINSICS.height))
    rays_cam = np.stack([(u - INTRINSICS.cx) / INTRINSICS.fx, (v - INTRINSICS.cy) / INTRINSICS.fy,
                         np.ones_like(u, dtype=float)], axis=-1)
    rays_table = rays_cam @ ROTATION  # R^T applied to each ray
    return ((z - CENTRE[2]) / rays_table[..., 2]).astype(np.float32)


@pytest.fixture(scope="module")
def calibration() -> Calibration:
    table = table_samples(20)
    return Calibration(table_to_image_truth(table), table, INTRINSICS)


# ----------------------------------------------------------------------------- fitting

def test_synthetic_camera_sees_the_table():
    corners = table_to_image_truth(np.array([[-0.38, -0.28], [0.38, -0.28], [0.38, 0.28], [-0.38, 0.28]]))
    assert (corners[:, 0] > 0).all() and (corners[:, 0] < 1280).all()
    assert (corners[:, 1] > 0).all() and (corners[:, 1] < 960).all()
    # the far edge (+y) is higher in the image and shorter than the near edge
    assert corners[2, 1] < corners[1, 1]
    assert corners[2, 0] - corners[3, 0] < corners[1, 0] - corners[0, 0]


def test_exact_recovery_without_noise():
    table = table_samples(20)
    image = table_to_image_truth(table)
    h = fit_homography(table, image)
    assert h[2, 2] == pytest.approx(1.0)
    np.testing.assert_allclose(h, TABLE_TO_IMAGE, rtol=1e-6, atol=1e-6 * np.abs(TABLE_TO_IMAGE).max())
    inverse = fit_homography(image, table)
    np.testing.assert_allclose(inverse @ TABLE_TO_IMAGE / (inverse @ TABLE_TO_IMAGE)[2, 2], np.eye(3), atol=1e-9)


def test_exact_recovery_from_four_points():
    table = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.25]])
    h = fit_homography(table, table_to_image_truth(table))
    test = grid()
    np.testing.assert_allclose(
        cv2.perspectiveTransform(test[None], h)[0], table_to_image_truth(test), atol=1e-6)


def test_noisy_fit_reprojects_within_half_a_pixel():
    rng = np.random.default_rng(1)
    table = table_samples(20, seed=2)
    image = table_to_image_truth(table) + rng.normal(0.0, 0.2, size=(20, 2))
    cal = Calibration(image, table)
    test = grid(10)
    error = np.linalg.norm(cal.table_to_image(test) - table_to_image_truth(test), axis=1)
    assert len(test) == 100
    assert error.max() < 0.5
    assert 0.0 < error.mean() < 0.3
    # the residuals are the noise seen on the table: 0.2 px at ~0.7 mm/px is a fraction of a millimetre
    residuals = cal.residuals_mm()
    assert residuals.shape == (20,)
    assert 0.01 < residuals.mean() < 0.5


def test_homography_is_invariant_to_units():
    """Normalisation makes the fit independent of the units of the points."""
    table = table_samples(12, seed=3)
    image = table_to_image_truth(table)
    h_m = fit_homography(image, table)
    h_mm = fit_homography(image, table * 1000.0)
    np.testing.assert_allclose(np.diag([1000.0, 1000.0, 1.0]) @ h_m, h_mm, rtol=1e-7, atol=1e-9)


@pytest.mark.parametrize("src, dst, word", [
    (np.zeros((3, 2)) + np.arange(3)[:, None] * [1.0, 0.5], np.eye(3, 2), "at least 4"),
    (np.zeros((5, 3)), np.zeros((5, 2)), "(N, 2)"),
    (np.zeros((5, 2)), np.zeros((4, 2)), "pair up"),
    ([[0, 0], [1, 0], [1, 1], ["a", 1]], np.eye(4, 2), "numbers"),
])
def test_malformed_input(src, dst, word):
    with pytest.raises(CalibrationError, match=word.replace("(", r"\(").replace(")", r"\)")):
        fit_homography(src, dst)


def test_three_pairs_message():
    table = table_samples(3)
    with pytest.raises(CalibrationError, match="need at least 4 point pairs, got 3"):
        Calibration(table_to_image_truth(table), table)


def test_collinear_points():
    table = np.c_[np.linspace(-0.3, 0.3, 8), 0.2 * np.linspace(-0.3, 0.3, 8)]
    with pytest.raises(CalibrationError, match="collinear"):
        Calibration(table_to_image_truth(table), table)


def test_nearly_collinear_points_with_noise():
    table = np.c_[np.linspace(-0.3, 0.3, 8), np.zeros(8)]
    image = table_to_image_truth(table) + np.random.default_rng(4).normal(0, 0.2, (8, 2))
    table += np.random.default_rng(5).normal(0, 1e-5, (8, 2))
    with pytest.raises(CalibrationError, match="collinear"):
        fit_homography(image, table)


def test_all_but_one_point_on_a_line():
    table = np.r_[np.c_[np.linspace(-0.3, 0.3, 6), np.zeros(6)], [[0.0, 0.2]]]
    with pytest.raises(CalibrationError, match="general position"):
        Calibration(table_to_image_truth(table), table)


def test_four_points_three_on_a_line():
    table = np.array([[-0.2, 0.0], [0.0, 0.0], [0.2, 0.0], [0.0, 0.2]])
    with pytest.raises(CalibrationError, match="general position"):
        fit_homography(table_to_image_truth(table), table)


def test_triangle_with_midpoints_is_enough():
    """Every line holds at most 3 of these 6 points, so 4 of them are in general position."""
    table = 0.3 * np.array([[0, 0], [1, 0], [0, 1], [0.5, 0], [0.5, 0.5], [0, 0.5]])
    h = fit_homography(table, table_to_image_truth(table))
    np.testing.assert_allclose(h, TABLE_TO_IMAGE, rtol=1e-6, atol=1e-6 * np.abs(TABLE_TO_IMAGE).max())


def test_duplicated_points():
    table = table_samples(6)
    table[4] = table[1]
    with pytest.raises(CalibrationError, match="duplicate.*1 and 4"):
        Calibration(table_to_image_truth(table), table)


def test_duplicated_image_point_only():
    table = table_samples(6)
    image = table_to_image_truth(table)
    image[5] = image[0]
    with pytest.raises(CalibrationError, match="duplicate calibration points: image points 0 and 5"):
        Calibration(image, table)


def test_all_points_the_same():
    with pytest.raises(CalibrationError, match="all 5 table points coincide"):
        Calibration(table_to_image_truth(table_samples(5)), np.tile([0.1, 0.2], (5, 1)))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_points(bad):
    table = table_samples(6)
    image = table_to_image_truth(table)
    image[2, 1] = bad
    with pytest.raises(CalibrationError, match="image point 2 is not finite"):
        Calibration(image, table)


def test_swapped_pairs_are_caught():
    table = np.array([[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]])
    image = table_to_image_truth(table)
    with pytest.raises(CalibrationError, match="swapped"):
        fit_homography(image[[1, 0, 2, 3]], table)


def test_errors_are_project_errors():
    assert issubclass(CalibrationError, VslError)


# ----------------------------------------------------------------------------- Calibration

def test_mapping_shapes_and_round_trip(calibration):
    p = np.array([0.12, -0.07])
    uv = calibration.table_to_image(p)
    assert uv.shape == (2,)
    np.testing.assert_allclose(uv, table_to_image_truth(p[None])[0], atol=1e-6)
    np.testing.assert_allclose(calibration.image_to_table(uv), p, atol=1e-9)
    many = calibration.image_to_table(table_to_image_truth(grid()))
    assert many.shape == (100, 2)
    np.testing.assert_allclose(many, grid(), atol=1e-9)
    np.testing.assert_allclose(calibration.homography @ calibration.inverse
                               / (calibration.homography @ calibration.inverse)[2, 2], np.eye(3), atol=1e-12)
    assert calibration.residuals_mm().max() < 1e-6


def test_calibration_is_immutable(calibration):
    with pytest.raises(ValueError):
        calibration.image_points[0, 0] = 5.0
    with pytest.raises(AttributeError):
        calibration.homography = np.eye(3)  # type: ignore[misc]


def test_dict_round_trip(calibration):
    d = json.loads(json.dumps(calibration.to_dict()))
    assert set(d) == {"image_points", "table_points", "intrinsics"}
    assert len(d["image_points"]) == 20 and len(d["image_points"][0]) == 2
    again = Calibration.from_dict(d)
    assert again.to_dict() == calibration.to_dict()
    np.testing.assert_allclose(again.homography, calibration.homography, rtol=1e-12)
    plain = Calibration(calibration.image_points, calibration.table_points)
    assert "intrinsics" not in plain.to_dict()
    assert Calibration.from_dict(plain.to_dict()).intrinsics is None


@pytest.mark.parametrize("change, message", [
    (lambda d: d.pop("image_points"), "demo.json: calibration.image_points: missing"),
    (lambda d: d.update(image_points=[[1, 2, 3]] * 20),
     "demo.json: calibration.image_points: expected a list of [u, v] pairs"),
    (lambda d: d.update(table_points="nope"), "demo.json: calibration.table_points: expected a list of [x, y]"),
    (lambda d: d.update(table_points=d["table_points"][:5]), "20 image_points but 5 table_points"),
    (lambda d: d.update(imagepoints=[]), "demo.json: calibration.imagepoints: unknown key"),
    (lambda d: d["intrinsics"].pop("fx"), "demo.json: calibration.intrinsics.fx: missing"),
    (lambda d: d["intrinsics"].update(width=12.5), "demo.json: calibration.intrinsics.width: expected a positive"),
    (lambda d: d.update(table_points=[[0.1, 0.0]] * 20), "demo.json: calibration: duplicate"),
])
def test_from_dict_names_the_key(calibration, change, message):
    d = json.loads(json.dumps(calibration.to_dict()))
    change(d)
    with pytest.raises(CalibrationError) as info:
        Calibration.from_dict(d, source="demo.json: calibration")
    assert message in str(info.value)


def test_from_dict_rejects_non_mapping():
    with pytest.raises(CalibrationError, match="calibration: expected a mapping"):
        Calibration.from_dict([1, 2])


# ----------------------------------------------------------------------------- camera pose, depth

def test_camera_pose_recovers_the_camera(calibration):
    pose = calibration.camera_pose()
    assert isinstance(pose, CameraPose)
    assert np.linalg.norm(pose.centre - CENTRE) < 1e-3
    np.testing.assert_allclose(pose.centre, CENTRE, atol=1e-9)
    np.testing.assert_allclose(pose.rotation, ROTATION, atol=1e-9)
    np.testing.assert_allclose(pose.translation, TRANSLATION, atol=1e-9)
    assert pose.height == pytest.approx(0.9 * math.cos(TILT), abs=1e-9)
    np.testing.assert_allclose(pose.nadir, [0.0, -0.9 * math.sin(TILT)], atol=1e-9)


def test_camera_pose_from_noisy_points_is_close():
    rng = np.random.default_rng(6)
    table = table_samples(20, seed=7)
    cal = Calibration(table_to_image_truth(table) + rng.normal(0, 0.2, (20, 2)), table, INTRINSICS)
    pose = cal.camera_pose()
    assert np.linalg.norm(pose.centre - CENTRE) < 0.01
    np.testing.assert_allclose(pose.rotation @ pose.rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(pose.rotation) == pytest.approx(1.0)


def test_camera_pose_needs_intrinsics(calibration):
    plain = Calibration(calibration.image_points, calibration.table_points)
    with pytest.raises(CalibrationError, match="intrinsics are needed"):
        plain.camera_pose()
    with pytest.raises(CalibrationError, match="intrinsics are needed"):
        height_map(plane_depth(0.0), plain)


def test_mirrored_table_points_are_reported(calibration):
    mirrored = Calibration(calibration.image_points, calibration.table_points[:, ::-1], INTRINSICS)
    with pytest.raises(CalibrationError, match="mirrored"):
        mirrored.camera_pose()


@pytest.mark.parametrize("z", [0.0, 0.03])
def test_height_map_of_a_plane(calibration, z):
    heights = height_map(plane_depth(z), calibration)
    assert heights.shape == (960, 1280) and heights.dtype == np.float32
    assert np.abs(heights - z).max() < 5e-4
    assert float(np.median(heights)) == pytest.approx(z, abs=1e-5)


def test_height_map_unknown_depth_is_nan(calibration):
    depth = plane_depth(0.0)
    depth[10, 20] = 0.0
    depth[30, 40] = np.nan
    heights = height_map(depth, calibration)
    assert np.isnan(heights[10, 20]) and np.isnan(heights[30, 40])
    assert np.isnan(heights).sum() == 2


def test_height_map_of_a_box_top(calibration):
    """Pixels seeing a 4 cm box top read 0.04; the table around it reads 0."""
    depth = plane_depth(0.0)
    u, v = np.round(project(np.array([[0.1, 0.05, 0.04]]))[0]).astype(int)
    depth[v - 5:v + 6, u - 5:u + 6] = plane_depth(0.04)[v - 5:v + 6, u - 5:u + 6]
    heights = height_map(depth, calibration)
    assert heights[v, u] == pytest.approx(0.04, abs=5e-4)
    assert heights[v + 10, u] == pytest.approx(0.0, abs=5e-4)


def test_height_map_checks_the_image_size(calibration):
    with pytest.raises(CalibrationError, match="640x480 but the intrinsics are for 1280x960"):
        height_map(np.ones((480, 640), np.float32), calibration)


def test_height_map_is_fast(calibration):
    depth = plane_depth(0.0)
    height_map(depth, calibration)
    start = time.perf_counter()
    height_map(depth, calibration)
    assert time.perf_counter() - start < 0.2


def test_correct_parallax_numbers():
    pose = CameraPose(rotation=DOWN.copy(), translation=-DOWN @ np.array([0.0, 0.0, 1.0]))
    assert pose.height == pytest.approx(1.0)
    np.testing.assert_allclose(pose.nadir, [0.0, 0.0])
    # seen at 0.5 m from the nadir, 0.2 m high under a camera 1 m up: really at 0.4 m
    np.testing.assert_allclose(correct_parallax([0.5, 0.0], 0.2, pose), [0.4, 0.0])
    many = correct_parallax([[0.5, 0.0], [-0.2, 0.4], [0.1, 0.1]], [0.2, 0.5, 0.0], pose)
    assert many.shape == (3, 2)
    np.testing.assert_allclose(many, [[0.4, 0.0], [-0.1, 0.2], [0.1, 0.1]])
    with pytest.raises(CalibrationError, match="not below the camera"):
        correct_parallax([0.0, 0.0], 1.5, pose)


def test_correct_parallax_undoes_the_projection(calibration):
    pose = calibration.camera_pose()
    tops = np.array([[0.1, 0.2, 0.05], [-0.3, -0.1, 0.12], [0.25, -0.2, 0.0]])
    seen_on_plane = calibration.image_to_table(project(tops))
    # an object top appears farther from the nadir than it really is
    nadir = pose.nadir
    assert np.linalg.norm(seen_on_plane[0] - nadir) > np.linalg.norm(tops[0, :2] - nadir)
    np.testing.assert_allclose(correct_parallax(seen_on_plane, tops[:, 2], pose), tops[:, :2], atol=1e-9)
    np.testing.assert_allclose(correct_parallax(seen_on_plane[0], 0.05, pose), tops[0, :2], atol=1e-9)


# ----------------------------------------------------------------------------- canvas, rectify

def test_canvas_geometry():
    canvas = Canvas(-0.38, -0.28, 0.38, 0.28)
    assert (canvas.width, canvas.height) == (760, 560)
    np.testing.assert_allclose(canvas.table_to_canvas([-0.38 + 0.0005, 0.28 - 0.0005]), [0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(canvas.table_to_canvas([0.0, 0.0]), [379.5, 279.5], atol=1e-9)
    np.testing.assert_allclose(canvas.canvas_to_table([759, 559]), [0.38 - 0.0005, -0.28 + 0.0005], atol=1e-12)
    # +y is up: a larger y has a smaller row; a larger x a larger column
    a, b = canvas.table_to_canvas(np.array([[0.0, 0.1], [0.1, 0.0]]))
    assert a[1] < 279.5 and a[0] == pytest.approx(379.5)
    assert b[0] > 379.5 and b[1] == pytest.approx(279.5)
    assert Canvas(0.0, 0.0, 0.1005, 0.05, resolution=0.002).width == 51


def test_canvas_round_trip():
    canvas = Canvas(-0.4, -0.3, 0.4, 0.3, resolution=0.0025)
    points = grid()
    np.testing.assert_allclose(canvas.canvas_to_table(canvas.table_to_canvas(points)), points, atol=1e-12)
    np.testing.assert_allclose(canvas.affine() @ [0.1, 0.2, 1.0],
                               [*canvas.table_to_canvas([0.1, 0.2]), 1.0], atol=1e-12)
    assert Canvas.from_dict(json.loads(json.dumps(canvas.to_dict()))) == canvas
    assert Canvas.from_dict({"xmin": 0, "ymin": 0, "xmax": 1, "ymax": 1}).resolution == 0.001


@pytest.mark.parametrize("d, message", [
    ({"xmin": 0, "ymin": 0, "xmax": 1}, "canvas.ymax: missing"),
    ({"xmin": 0, "ymin": "0", "xmax": 1, "ymax": 1}, "canvas.ymin: expected a finite number"),
    ({"xmin": 1, "ymin": 0, "xmax": 0, "ymax": 1}, "canvas is empty"),
    ({"xmin": 0, "ymin": 0, "xmax": 1, "ymax": 1, "resolution": -1}, "resolution must be positive"),
])
def test_canvas_errors(d, message):
    with pytest.raises(CalibrationError, match=message):
        Canvas.from_dict(d)


def _table_square(centre, side):
    x, y = centre
    h = side / 2
    return np.array([[x - h, y - h], [x + h, y - h], [x + h, y + h], [x - h, y + h]])


def _fill_table_polygon(image, calibration, polygon, colour):
    shift = 4  # sub-pixel vertices
    pix = np.round(calibration.table_to_image(polygon) * (1 << shift)).astype(np.int32)
    cv2.fillPoly(image, [pix], colour, lineType=cv2.LINE_AA, shift=shift)


def test_rectify_puts_features_where_they_are_on_the_table(calibration):
    image = np.full((960, 1280, 3), 255, np.uint8)
    _fill_table_polygon(image, calibration, _table_square((0.1, 0.05), 0.03), (255, 0, 0))
    _fill_table_polygon(image, calibration, _table_square((-0.2, 0.2), 0.02), (0, 0, 255))
    canvas = Canvas(-0.38, -0.28, 0.38, 0.28, resolution=0.001)
    top = rectify(image, calibration, canvas)
    assert top.shape == (560, 760, 3) and top.dtype == np.uint8
    for centre, channel in (((0.1, 0.05), 0), ((-0.2, 0.2), 2)):
        other = 2 - channel
        blob = (255 - top[..., other].astype(float)) * (top[..., channel] > 128)
        rows, cols = np.indices(blob.shape)
        found = np.array([(blob * cols).sum(), (blob * rows).sum()]) / blob.sum()
        expected = canvas.table_to_canvas(centre)
        assert np.linalg.norm(found - expected) < 1.0
    # the red square is 30 mm wide on a 1 mm canvas
    red = (top[..., 0] > 128) & (top[..., 1] < 128)
    assert abs(red.any(axis=0).sum() - 30) <= 2
    # the blue square (y = 0.2) is above the red one (y = 0.05) in the rectified image
    blue_rows = np.nonzero(((top[..., 2] > 128) & (top[..., 1] < 128)).any(axis=1))[0]
    red_rows = np.nonzero(red.any(axis=1))[0]
    assert blue_rows.max() < red_rows.min()


def test_rectification_matrix_maps_points(calibration):
    canvas = Canvas(-0.38, -0.28, 0.38, 0.28)
    m = rectification_matrix(calibration, canvas)
    uv = table_to_image_truth(np.array([[0.1, 0.05]]))
    np.testing.assert_allclose(cv2.perspectiveTransform(uv[None], m)[0, 0],
                               canvas.table_to_canvas([0.1, 0.05]), atol=1e-6)


def test_rectify_float_maps_and_masks(calibration):
    canvas = Canvas(-0.38, -0.28, 0.38, 0.28, resolution=0.002)
    heights = height_map(plane_depth(0.03), calibration)
    heights[:, :100] = np.nan
    top = rectify(heights, calibration, canvas, border_value=np.nan)
    assert top.dtype == np.float32 and top.shape == (280, 380)
    valid = top[np.isfinite(top)]
    assert valid.size > 0.8 * top.size
    assert np.abs(valid - 0.03).max() < 5e-4
    # the NaN strip on the image's left edge lands near the table's left edge
    col, row = np.round(canvas.table_to_canvas([-0.375, -0.27])).astype(int)
    assert np.isnan(top[row, col])
    col, row = np.round(canvas.table_to_canvas([0.0, 0.0])).astype(int)
    assert top[row, col] == pytest.approx(0.03, abs=5e-4)
    mask = np.zeros((960, 1280), bool)
    mask[400:600, 500:800] = True
    warped = rectify(mask, calibration, canvas, interpolation=cv2.INTER_NEAREST)
    assert warped.dtype == np.bool_ and 0 < warped.sum() < warped.size
