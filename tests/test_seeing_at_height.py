"""Seeing at height: a textured square high above the table, in images synthesised by projecting it
through a known camera, is found where it truly is (within millimetres and a degree) by matching in
the plane of its top, where matching in the table plane is centimetres off or finds nothing."""

from __future__ import annotations

import math
import sys

import cv2
import numpy as np
import pytest

from vsl.camera.calibration import Calibration
from vsl.learning.task import Observation
from vsl.perception.matching import MatchParams, NotFoundError, candidate_height, find_all, find_best_match
from vsl.perception.view import TopView, table_canvas
from vsl.records import Intrinsics, Snapshot

from tilted_camera import CENTRE, ROTATION, TRANSLATION

INTRINSICS = Intrinsics(fx=1250.0, fy=1250.0, cx=639.5, cy=479.5, width=1280, height=960)
K = INTRINSICS.matrix()
TABLE_COLOUR = (205, 195, 175)
SIDE = 0.06  # the square's side (m)


def project(points3: np.ndarray) -> np.ndarray:
    cam = np.asarray(points3, float) @ ROTATION.T + TRANSLATION
    pix = cam @ K.T
    return pix[:, :2] / pix[:, 2:3]


def texture(seed: int = 3, size: int = 240) -> np.ndarray:
    """A square of random blobs and strokes in many colours: plenty for SIFT, unlike any other."""
    rng = np.random.default_rng(seed)
    img = np.full((size, size, 3), (90, 140, 200), np.uint8)
    for _ in range(40):
        colour = tuple(int(c) for c in rng.integers(0, 256, 3))
        if rng.random() < 0.5:
            centre = tuple(int(c) for c in rng.integers(0, size, 2))
            cv2.circle(img, centre, int(rng.integers(5, 25)), colour, -1)
        else:
            a, b = (tuple(int(c) for c in rng.integers(0, size, 2)) for _ in range(2))
            cv2.line(img, a, b, colour, int(rng.integers(2, 6)))
    # about a millimetre a pixel, as finely as the camera sees it: finer detail would alias
    return cv2.resize(img, (size // 4, size // 4), interpolation=cv2.INTER_AREA)


def render(squares: list[tuple[np.ndarray, float, float]], tex: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """RGB and depth of the table with flat squares (centre, yaw, height) of ``tex`` over it, each
    pixel's ray cut with the plane of each square (the nearest wins) or with the table."""
    u, v = np.meshgrid(np.arange(INTRINSICS.width, dtype=float), np.arange(INTRINSICS.height, dtype=float))
    rays = np.stack([(u - INTRINSICS.cx) / INTRINSICS.fx, (v - INTRINSICS.cy) / INTRINSICS.fy, np.ones_like(u)], -1)
    rays = rays @ ROTATION  # in the table frame; depth along the optical axis is the ray's parameter
    depth = ((0.0 - CENTRE[2]) / rays[..., 2]).astype(np.float32)
    rgb = np.empty(u.shape + (3,), np.uint8)
    rgb[:] = TABLE_COLOUR
    n = tex.shape[0]
    for centre, yaw, height in squares:
        lam = (height - CENTRE[2]) / rays[..., 2]
        x, y = CENTRE[0] + lam * rays[..., 0] - centre[0], CENTRE[1] + lam * rays[..., 1] - centre[1]
        c, s = math.cos(yaw), math.sin(yaw)
        a, b = c * x + s * y, -s * x + c * y  # the square's own axes
        inside = (np.abs(a) < SIDE / 2) & (np.abs(b) < SIDE / 2) & (lam < depth + 1e-6)
        cols = ((a / SIDE + 0.5) * n - 0.5).astype(np.float32)
        rows = ((0.5 - b / SIDE) * n - 0.5).astype(np.float32)
        sampled = cv2.remap(tex, cols, rows, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        rgb[inside] = sampled[inside]
        depth[inside] = lam[inside]
    return rgb, depth


@pytest.fixture(scope="module")
def calibration() -> Calibration:
    table = np.random.default_rng(0).uniform([-0.35, -0.26], [0.35, 0.26], size=(20, 2))
    return Calibration(project(np.c_[table, np.zeros(len(table))]), table, INTRINSICS)


@pytest.fixture(scope="module")
def canvas(calibration):
    return table_canvas(calibration, max_height=0.25)


def view(calibration, canvas, squares, depth: bool = True, camera: bool = True) -> TopView:
    rgb, d = render(squares, texture())
    v = TopView.from_snapshot(Snapshot(rgb, d if depth else None, INTRINSICS), calibration, canvas)
    return v if camera else TopView(v.rgb, None, v.canvas, None)


def observation(demo: TopView, centre: np.ndarray, height: float) -> Observation:
    frame = SIDE * 1.15
    core = demo.features().within(centre, frame / 2)
    return Observation(1, "pre", demo, np.asarray(centre, float), height, 2.5 * frame, frame, core)


DEMO = (np.array([-0.10, 0.05]), math.radians(10.0))
WORLD = (np.array([0.17, 0.13]), math.radians(-35.0))  # 0.37 m from the point below the camera


def pose_error(match, truth: tuple[np.ndarray, float]) -> tuple[float, float]:
    mm = 1000 * float(np.linalg.norm(match.point - truth[0]))
    deg = abs(math.degrees(math.remainder(DEMO[1] + match.theta - truth[1], 2 * math.pi)))
    return mm, deg


def test_the_canvas_holds_the_top_of_a_tall_thing_at_the_corner(calibration, canvas):
    pose = calibration.camera_pose()
    corner = np.array([0.30, 0.20])  # far from the point below the camera, and still in the image
    seen = pose.nadir + (corner - pose.nadir) * pose.height / (pose.height - 0.25)
    flat = table_canvas(calibration)
    assert not (flat.xmin <= seen[0] <= flat.xmax and flat.ymin <= seen[1] <= flat.ymax)
    assert canvas.xmin <= seen[0] <= canvas.xmax and canvas.ymin <= seen[1] <= canvas.ymax


def test_the_height_of_a_top_25_cm_up_is_found_from_its_true_position(calibration, canvas):
    world = view(calibration, canvas, [(WORLD[0], WORLD[1], 0.25)])
    assert world.height_at(WORLD[0]) == pytest.approx(0.25, abs=0.002)
    assert world.height_at(np.array([-0.2, -0.1])) == pytest.approx(0.0, abs=0.002)  # the bare table
    # the view from straight above shows the top where it truly is
    ortho_h = world.ortho_height
    col, row = np.round(world.to_pixels(WORLD[0])).astype(int)
    assert ortho_h[row, col] == pytest.approx(0.25, abs=0.002)


@pytest.mark.parametrize("height", [0.12, 0.20, 0.25])
def test_a_square_high_up_is_found_in_the_plane_of_its_top(calibration, canvas, height):
    """Learned on the table, found 12-25 cm up by depth: within 3 mm and 1 degree."""
    demo = view(calibration, canvas, [(DEMO[0], DEMO[1], 0.0)])
    obs = observation(demo, DEMO[0], 0.0)
    world = view(calibration, canvas, [(WORLD[0], WORLD[1], height)])
    match = find_best_match(world, obs, MatchParams())
    mm, deg = pose_error(match, WORLD)
    assert mm < 3.0 and deg < 1.0, (mm, deg)
    assert candidate_height(world, match.candidate, obs.anchor) == pytest.approx(height, abs=0.003)
    # in the table plane the same top is a third larger and centimetres away: no rigid match
    flat = view(calibration, canvas, [(WORLD[0], WORLD[1], height)], depth=False, camera=False)
    try:
        far = find_best_match(flat, obs, MatchParams())
    except NotFoundError:
        return
    assert pose_error(far, WORLD)[0] > 10.0


def test_without_depth_the_plane_is_the_height_it_had_in_the_demonstration(calibration, canvas):
    """A top seen 20 cm up in the demonstration (with depth) and again, elsewhere, by a camera that
    gives colour only: matched in the plane z = 0.2, within 3 mm and 1 degree."""
    demo = view(calibration, canvas, [(DEMO[0], DEMO[1], 0.20)])
    obs = observation(demo, DEMO[0], 0.20)
    world = view(calibration, canvas, [(WORLD[0], WORLD[1], 0.20)], depth=False)
    assert world.height is None and world.camera is not None
    match = find_best_match(world, obs, MatchParams())
    mm, deg = pose_error(match, WORLD)
    assert mm < 3.0 and deg < 1.0, (mm, deg)
    assert candidate_height(world, match.candidate, obs.anchor) == pytest.approx(0.20)
    flat = view(calibration, canvas, [(WORLD[0], WORLD[1], 0.20)], depth=False, camera=False)
    try:
        far = find_best_match(flat, obs, MatchParams())
    except NotFoundError:
        return
    assert pose_error(far, WORLD)[0] > 10.0


def stripes(seed: int, period: int, dots: int, size: int = 240) -> np.ndarray:
    """Fine diagonal stripes with a few dots: a top that keeps few SIFT features, repeating ones."""
    rng = np.random.default_rng(seed)
    img = np.full((size, size, 3), (235, 235, 235), np.uint8)
    for k in range(-size, 2 * size, period):
        cv2.line(img, (k, 0), (k + size // 2, size), (60, 60, 200), period // 2)
    for _ in range(dots):
        cv2.circle(img, tuple(int(c) for c in rng.integers(30, size - 30, 2)), int(rng.integers(8, 16)),
                   tuple(int(c) for c in rng.integers(0, 256, 3)), -1)
    return cv2.resize(img, (size // 4, size // 4), interpolation=cv2.INTER_AREA)


@pytest.mark.parametrize("side,period,dots,seed", [(0.03, 12, 2, 1), (0.03, 16, 1, 0), (0.035, 16, 2, 2), (0.04, 12, 1, 2)])
def test_a_small_striped_top_with_few_features_is_still_found(calibration, canvas, monkeypatch, side, period,
                                                               dots, seed):
    """A 3-4 cm top of fine stripes 6 cm up keeps too few features for SIFT's usual consensus of six:
    a smaller one finds it (within 3 mm and 2 degrees) when the usual one finds nothing, where a thing
    is looked for; telling look-alikes apart (find_all's default) keeps the usual one."""
    monkeypatch.setattr(sys.modules[__name__], "SIDE", side)
    tex = stripes(seed, period, dots)
    demo_rgb, demo_d = render([(DEMO[0], DEMO[1], 0.06)], tex)
    world_rgb, world_d = render([(WORLD[0], WORLD[1], 0.06)], tex)
    demo = TopView.from_snapshot(Snapshot(demo_rgb, demo_d, INTRINSICS), calibration, canvas)
    world = TopView.from_snapshot(Snapshot(world_rgb, world_d, INTRINSICS), calibration, canvas)
    frame = side * 1.15
    obs = Observation(1, "pre", demo, DEMO[0], 0.06, 2.5 * frame, frame, demo.features().within(DEMO[0], frame / 2))
    assert not find_all(world, obs, MatchParams())  # the usual consensus: nothing
    match = find_best_match(world, obs, MatchParams())
    mm, deg = pose_error(match, WORLD)
    assert match.candidate.method == "sift" and mm < 3.0 and deg < 2.0, (mm, deg)
    found = find_all(world, obs, MatchParams(), few=True)
    assert found and 1000 * np.linalg.norm(found[0].transform[:2, :2] @ DEMO[0] + found[0].transform[:2, 2]
                                           - WORLD[0]) < 3.0
