"""Tests for vsl.camera.fiducials on synthetic camera images of markers lying on a white table."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest

from vsl.camera.calibration import Calibration
from vsl.errors import CalibrationError
from vsl.camera.fiducials import FiducialLayout, Marker, calibrate, default_layout, detect_fiducials
from vsl.records import Intrinsics

INTRINSICS = Intrinsics(fx=1250.0, fy=1250.0, cx=640.0, cy=480.0, width=1280, height=960)
QUIET_ZONE = 0.25


def camera_homography(tilt_deg: float = 15.0, distance: float = 0.9, yaw_deg: float = 0.0) -> np.ndarray:
    """Table -> image homography of a pinhole camera facing the table origin from ``distance``."""
    tilt, yaw = math.radians(tilt_deg), math.radians(yaw_deg)
    centre = np.array([0.0, -distance * math.sin(tilt), distance * math.cos(tilt)])
    down = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
    pitch = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(tilt), math.sin(tilt)], [0.0, -math.sin(tilt), math.cos(tilt)]])
    roll = np.array([[math.cos(yaw), -math.sin(yaw), 0.0], [math.sin(yaw), math.cos(yaw), 0.0], [0.0, 0.0, 1.0]])
    rotation = roll @ pitch @ down
    t = -rotation @ centre
    g = INTRINSICS.matrix() @ np.column_stack([rotation[:, 0], rotation[:, 1], t])
    return g / g[2, 2]


def apply(h: np.ndarray, points: np.ndarray) -> np.ndarray:
    p = np.c_[points, np.ones(len(points))] @ h.T
    return p[:, :2] / p[:, 2:3]


def render(layout: FiducialLayout, table_to_image: np.ndarray, ids=None, pixels: int = 60) -> np.ndarray:
    """A white table with the layout's markers (or those in ``ids``) warped into the camera image."""
    image = np.full((INTRINSICS.height, INTRINSICS.width, 3), 255, np.uint8)
    for m in layout.markers:
        if ids is not None and m.id not in ids:
            continue
        picture = layout.marker_image(m.id, pixels, QUIET_ZONE)
        n = picture.shape[0]
        # picture edges (pixel centres at integers, so edges at -0.5 and n - 0.5) -> table quad
        edges = np.array([[-0.5, -0.5], [n - 0.5, -0.5], [n - 0.5, n - 0.5], [-0.5, n - 0.5]])
        half = m.size * (1 + 2 * QUIET_ZONE) / 2
        quad = np.array([[m.x - half, m.y + half], [m.x + half, m.y + half],
                         [m.x + half, m.y - half], [m.x - half, m.y - half]])
        to_image = cv2.getPerspectiveTransform(edges.astype(np.float32),
                                               apply(table_to_image, quad).astype(np.float32))
        warped = cv2.warpPerspective(picture, to_image, (INTRINSICS.width, INTRINSICS.height),
                                     flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                                     borderValue=(255, 255, 255))
        image = np.minimum(image, warped)
    return image


@pytest.fixture(scope="module")
def scene() -> tuple[np.ndarray, np.ndarray]:
    g = camera_homography()
    return render(default_layout(), g), g


def test_default_layout():
    layout = default_layout()
    assert layout.dictionary == "DICT_4X4_50"
    assert [m.id for m in layout.markers] == [0, 1, 2, 3]
    assert {(m.x, m.y) for m in layout.markers} == {(-0.33, -0.235), (0.33, -0.235), (0.33, 0.235), (-0.33, 0.235)}
    assert all(m.size == 0.05 for m in layout.markers)
    # markers and their quiet zones fit in the 0.76 x 0.56 m area
    for m in layout.markers:
        reach = m.size * (1 + 2 * QUIET_ZONE) / 2
        assert abs(m.x) + reach <= 0.38 and abs(m.y) + reach <= 0.28


def test_table_corners_in_aruco_order():
    corners = Marker(7, 0.1, -0.2, 0.04).table_corners()
    np.testing.assert_allclose(corners, [[0.08, -0.18], [0.12, -0.18], [0.12, -0.22], [0.08, -0.22]])


def test_marker_image():
    layout = default_layout()
    picture = layout.marker_image(2, 60, quiet_zone=0.25)
    assert picture.shape == (90, 90, 3) and picture.dtype == np.uint8
    assert (picture[:15] == 255).all() and (picture[:, -15:] == 255).all()  # white quiet zone
    assert (picture[15:25, 15:75] == 0).all()  # black border cell (10 px) of the 6-cell marker
    grey = cv2.aruco.generateImageMarker(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), 2, 60)
    np.testing.assert_array_equal(picture[15:75, 15:75, 0], grey)
    assert layout.marker_image(0, 60, quiet_zone=0.0).shape == (60, 60, 3)
    with pytest.raises(CalibrationError, match="not in the fiducial layout"):
        layout.marker_image(9, 60)
    with pytest.raises(CalibrationError, match="at least 6 pixels"):
        layout.marker_image(0, 4)


def test_detect_all_markers(scene):
    image, g = scene
    layout = default_layout()
    image_points, table_points = detect_fiducials(image, layout)
    assert image_points.shape == (16, 2) and table_points.shape == (16, 2)
    np.testing.assert_allclose(table_points, np.concatenate([m.table_corners() for m in layout.markers]))
    # each detected corner is where the camera sees that table corner
    assert np.abs(image_points - apply(g, table_points)).max() < 0.5


def test_calibrate_maps_marker_centres_within_a_millimetre(scene):
    image, g = scene
    layout = default_layout()
    cal = calibrate(image, layout, INTRINSICS)
    assert isinstance(cal, Calibration) and cal.intrinsics == INTRINSICS
    for m in layout.markers:
        centre_pixel = apply(g, np.array([[m.x, m.y]]))[0]
        error_mm = 1000 * np.linalg.norm(cal.image_to_table(centre_pixel) - [m.x, m.y])
        assert error_mm < 1.0
    assert cal.residuals_mm().max() < 1.0
    # between the markers too: the table origin
    assert 1000 * np.linalg.norm(cal.image_to_table(apply(g, np.zeros((1, 2)))[0])) < 1.0


def test_detect_with_a_rotated_oblique_camera():
    g = camera_homography(tilt_deg=30.0, distance=1.1, yaw_deg=20.0)
    layout = default_layout()
    cal = calibrate(render(layout, g), layout)
    assert len(cal.image_points) == 16
    for m in layout.markers:
        error_mm = 1000 * np.linalg.norm(cal.image_to_table(apply(g, np.array([[m.x, m.y]]))[0]) - [m.x, m.y])
        assert error_mm < 1.5


def test_two_markers_are_enough():
    g = camera_homography()
    layout = default_layout()
    image_points, table_points = detect_fiducials(render(layout, g, ids={1, 3}), layout)
    assert len(image_points) == 8
    np.testing.assert_allclose(table_points[:4], layout.markers[1].table_corners())


def test_one_marker_is_not_enough():
    layout = default_layout()
    image = render(layout, camera_homography(), ids={2})
    with pytest.raises(CalibrationError, match=r"found 1 of 4 fiducial markers \(ids \[2\]\); need at least 2"):
        calibrate(image, layout)


def test_no_markers():
    with pytest.raises(CalibrationError, match="found 0 of 4.*need at least"):
        detect_fiducials(np.full((480, 640, 3), 255, np.uint8), default_layout())


def test_ids_outside_the_layout_are_ignored(scene):
    image, _ = scene
    two = FiducialLayout("DICT_4X4_50", (Marker(0, -0.33, -0.235, 0.05), Marker(2, 0.33, 0.235, 0.05)))
    image_points, table_points = detect_fiducials(image, two)
    assert len(image_points) == 8
    np.testing.assert_allclose(table_points[4:], two.markers[1].table_corners())


def test_layout_dict_round_trip():
    layout = default_layout()
    again = FiducialLayout.from_dict(json.loads(json.dumps(layout.to_dict())))
    assert again == layout
    assert again.to_dict() == layout.to_dict()


@pytest.mark.parametrize("change, message", [
    (lambda d: d.pop("markers"), "fiducials.markers: missing"),
    (lambda d: d["markers"][1].pop("size"), "fiducials.markers[1].size: missing"),
    (lambda d: d["markers"][0].update(x="left"), "fiducials.markers[0].x: expected a finite number"),
    (lambda d: d["markers"][2].update(id=1), "marker id 1 more than once"),
    (lambda d: d["markers"][2].update(id=77), "marker id 77 is not in DICT_4X4_50"),
    (lambda d: d.update(dictionary="DICT_9X9_1"), "unknown ArUco dictionary"),
    (lambda d: d["markers"][3].update(size=0), "fiducials.markers[3]: marker 3: size must be a positive"),
])
def test_layout_from_dict_errors(change, message):
    d = default_layout().to_dict()
    change(d)
    with pytest.raises(CalibrationError) as info:
        FiducialLayout.from_dict(d)
    assert message in str(info.value)
