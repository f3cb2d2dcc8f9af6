"""The rendered camera: intrinsics are consistent with the renderer, and the robot
calibrates itself from the fiducials to within 2 mm over the table."""

import numpy as np
import pybullet as p
import pytest

from sim.camera import CameraSpec, project
from sim.scene import Scene
from vsl.camera.pose import height_map
from vsl.camera.fiducials import calibrate


@pytest.fixture(scope="module")
def rendered():
    client = p.connect(p.DIRECT)
    scene = Scene(client)
    snap = scene.observe()
    yield scene, snap
    scene.close()
    p.disconnect(client)


def test_camera_is_tilted_between_10_and_20_degrees():
    spec = CameraSpec()
    axis = np.asarray(spec.target) - spec.eye
    tilt = np.degrees(np.arccos(-axis[2] / np.linalg.norm(axis)))
    assert 10.0 <= tilt <= 20.0
    assert (spec.width, spec.height) == (1280, 960)


def test_calibration_from_rendered_fiducials_is_within_2mm(rendered):
    scene, snap = rendered
    cal = calibrate(snap.rgb, scene.fiducials, snap.intrinsics)
    assert len(cal.image_points) == 16
    xs, ys = np.meshgrid(np.linspace(-0.32, 0.32, 9), np.linspace(-0.22, 0.22, 7))
    truth = np.stack([xs.ravel(), ys.ravel()], 1)
    pixels = project(scene.camera, np.column_stack([truth, np.zeros(len(truth))]))
    err_mm = np.linalg.norm(cal.image_to_table(pixels) - truth, axis=1) * 1000
    print(f"calibration error over {len(truth)} table points: median {np.median(err_mm):.2f} mm, "
          f"max {err_mm.max():.2f} mm")
    assert np.median(err_mm) <= 2.0
    assert err_mm.max() <= 4.0


def test_camera_pose_and_depth_heights_match_truth(rendered):
    scene, snap = rendered
    cal = calibrate(snap.rgb, scene.fiducials, snap.intrinsics)
    pose = cal.camera_pose()
    assert np.linalg.norm(pose.centre - scene.camera.eye) < 0.01
    heights = height_map(snap.depth, cal)
    table = heights[100:860, 100:1180]
    assert abs(float(np.nanmedian(table))) < 0.002


def test_rendered_depth_matches_projection(rendered):
    scene, snap = rendered
    # a table point's depth along the optical axis equals what the renderer returned there
    pt = np.array([[0.1, -0.05, 0.0]])
    u, v = project(scene.camera, pt)[0]
    fwd = np.asarray(scene.camera.target) - scene.camera.eye
    fwd /= np.linalg.norm(fwd)
    expected = float((pt[0] - scene.camera.eye) @ fwd)
    assert snap.depth[int(round(v)), int(round(u))] == pytest.approx(expected, abs=0.003)
