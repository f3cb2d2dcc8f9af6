"""Lens distortion: a demonstration taken through a distorting lens, with its coefficients in
demo.json, learns the same poses as the pinhole original; without them it does not."""

import json
import math
import shutil

import cv2
import numpy as np
import pytest

import vsl
from vsl.camera.calibration import Calibration
from vsl.learning.demonstration import load_demonstration, save_demonstration
from vsl.errors import CalibrationError, DemonstrationError
from vsl.io import depth_to_mm_png, read_depth_mm, read_rgb, write_png
from vsl.camera.lens import Lens, folder_lens, read_world
from vsl.records import Intrinsics

#: a visibly barrel-distorted lens, OpenCV's (k1, k2, p1, p2)
BARREL = (-0.25, 0.08, 0.001, -0.001)
POSITION_MM, ANGLE_DEG = 5.0, 3.0


@pytest.fixture(scope="module")
def roof_demo(tmp_path_factory):
    """The roof placement (three roofs, each turned on its way) recorded by the simulated tutor."""
    from sim.taskfile import load_task
    from sim.tutor import record_demonstration
    from sim.world import SimWorld

    task = load_task("roof-placement")
    with SimWorld.create(task, with_robot=False) as world:
        world.lay_out_demonstration(np.random.default_rng(0))
        demo = record_demonstration(world.scene, task)
    return save_demonstration(tmp_path_factory.mktemp("lens") / "roofs", demo)


def _manifest(folder):
    return json.loads((folder / "demo.json").read_text())


def _write_manifest(folder, manifest):
    (folder / "demo.json").write_text(json.dumps(manifest))


def colour_only(src, dst):
    """``src`` without its depth images."""
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("*_depth.png"))
    manifest = _manifest(dst)
    for op in manifest["operations"]:
        op.pop("pre_depth", None)
        op.pop("post_depth", None)
    _write_manifest(dst, manifest)
    return dst


def distorted(src, dst, coefficients, with_coefficients=True):
    """``src`` as a camera with the lens ``coefficients`` would have taken it: every image
    distorted (depth by the nearest pixel), the calibration's image points moved where the
    lens shows them (they are measurements in the raw image), and, if ``with_coefficients``,
    the coefficients beside the intrinsics."""
    manifest = _manifest(src)
    cal = manifest["calibration"]
    lens = Lens(Intrinsics.from_dict(cal["intrinsics"]), tuple(coefficients))
    dst.mkdir()
    for op in manifest["operations"]:
        for key, name in op.items():
            if key.endswith("_depth"):
                depth = lens.distort_image(read_depth_mm(src / name), cv2.INTER_NEAREST)
                write_png(dst / name, depth_to_mm_png(depth))
            else:
                write_png(dst / name, lens.distort_image(read_rgb(src / name)))
    cal["image_points"] = lens.distort_points(cal["image_points"]).tolist()
    if with_coefficients:
        cal["intrinsics"]["distortion"] = list(coefficients)
    _write_manifest(dst, manifest)
    return dst


def pose_errors(reference, learned):
    """Per pick and place of every operation: position (x, y and top) error in mm, yaw error in
    degrees (the footprint's long axis, modulo a half turn), and the error on the table (x, y) alone in mm."""
    assert len(reference.operations) == len(learned.operations)
    out = []
    for a, b in zip(reference.operations, learned.operations):
        for fa, fb in ((a.pick, b.pick), (a.place, b.place)):
            mm = 1000 * math.dist([*fa.centre, fa.top], [*fb.centre, fb.top])
            turn = abs((fa.yaw - fb.yaw + math.pi / 2) % math.pi - math.pi / 2)
            out.append((mm, math.degrees(turn), 1000 * math.dist(fa.centre, fb.centre)))
    return np.array(out)


@pytest.mark.parametrize("depth", [True, False], ids=["rgb-d", "colour-only"])
def test_a_distorted_demonstration_learns_the_poses_of_the_pinhole_one(roof_demo, tmp_path, depth):
    original = roof_demo if depth else colour_only(roof_demo, tmp_path / "plain")
    reference = vsl.learn_folder(original)
    assert any(abs(op.pick.yaw) > math.radians(10) for op in reference.operations)  # turned objects are tested
    corrected = pose_errors(reference, vsl.learn_folder(distorted(original, tmp_path / "lens", BARREL)))
    ignored = pose_errors(reference, vsl.learn_folder(distorted(original, tmp_path / "pinhole", BARREL, False)))
    print(f"\n{'rgb-d' if depth else 'colour-only'}: with the coefficients worst {corrected[:, 0].max():.2f} mm, "
          f"{corrected[:, 1].max():.2f} deg; without them worst {ignored[:, 0].max():.2f} mm, "
          f"{ignored[:, 1].max():.2f} deg")
    assert corrected[:, 0].max() <= POSITION_MM and corrected[:, 1].max() <= ANGLE_DEG, corrected
    # the same images read as a pinhole camera's: the poses are off by more than the tolerance, and
    # on the table many times what the lens model leaves (a top's height without depth is an
    # estimate either way: a roof's, from its outline, 14-18 mm for 21, the lens or not)
    assert ignored[:, 0].max() > POSITION_MM and ignored[:, 2].max() > 5 * corrected[:, 2].max(), ignored


def test_the_lens_model_is_opencvs_and_undistortion_inverts_it():
    k = Intrinsics(800.0, 780.0, 322.0, 238.0, 640, 480)
    lens = Lens(k, BARREL + (0.01,))
    u, v = np.meshgrid(np.linspace(0, 639, 17), np.linspace(0, 479, 13))
    pixels = np.column_stack([u.ravel(), v.ravel()])
    rays = np.column_stack([(pixels[:, 0] - k.cx) / k.fx, (pixels[:, 1] - k.cy) / k.fy, np.ones(len(pixels))])
    seen, _ = cv2.projectPoints(rays, np.zeros(3), np.zeros(3), k.matrix(), np.array(lens.coefficients))
    np.testing.assert_allclose(lens.distort_points(pixels), seen.reshape(-1, 2), atol=1e-6)
    np.testing.assert_allclose(lens.undistort_points(lens.distort_points(pixels)), pixels, atol=1e-4)


def test_images_are_undistorted_bilinearly_and_depth_by_the_nearest_pixel():
    k = Intrinsics(400.0, 400.0, 159.5, 119.5, 320, 240)
    lens = Lens(k, BARREL)
    rng = np.random.default_rng(1)
    rgb = cv2.resize(rng.integers(0, 255, (24, 32, 3), dtype=np.uint8), (320, 240), interpolation=cv2.INTER_CUBIC)
    back = lens.undistort_rgb(lens.distort_image(rgb))
    assert np.abs(back[20:-20, 20:-20].astype(int) - rgb[20:-20, 20:-20]).mean() < 3.0
    depth = np.where(rng.random((240, 320)) < 0.5, 0.9, 1.1).astype(np.float32)
    out = lens.undistort_depth(depth)
    assert set(np.unique(out)) <= {0.0, np.float32(0.9), np.float32(1.1)}  # no depth between two surfaces
    assert lens._maps(rgb, "x")[0] is lens._maps(depth, "y")[0]  # the maps are made once per camera
    with pytest.raises(vsl.VslError, match="x: 160x120, but the lens's camera takes 320x240"):
        lens.undistort_rgb(rgb[::2, ::2], "x")


def test_the_loaded_demonstration_is_undistorted_and_saves_as_a_pinhole_one(roof_demo, tmp_path):
    folder = distorted(roof_demo, tmp_path / "lens", BARREL)
    demo = load_demonstration(folder)
    assert demo.lens is not None and demo.lens.coefficients == BARREL
    original = load_demonstration(roof_demo)
    np.testing.assert_allclose(demo.calibration.image_points, original.calibration.image_points, atol=1e-4)
    diff = np.abs(demo.operations[0].pre.rgb.astype(int) - original.operations[0].pre.rgb).mean()
    assert diff < 3.0, diff
    assert folder_lens(folder) == demo.lens and folder_lens(roof_demo) is None
    copy = load_demonstration(save_demonstration(tmp_path / "copy", demo))
    assert copy.lens is None and "distortion" not in _manifest(tmp_path / "copy")["calibration"]["intrinsics"]
    assert np.array_equal(copy.operations[0].pre.rgb, demo.operations[0].pre.rgb)
    np.testing.assert_allclose(copy.calibration.image_points, demo.calibration.image_points)


def test_a_world_image_is_undistorted_with_the_demonstrations_lens(roof_demo, tmp_path):
    folder = distorted(roof_demo, tmp_path / "lens", BARREL)
    rgb, depth = read_world(folder, folder / "op02_pre.png", folder / "op02_pre_depth.png")
    assert np.abs(rgb.astype(int) - read_rgb(roof_demo / "op02_pre.png")).mean() < 3.0
    truth = read_depth_mm(roof_demo / "op02_pre_depth.png")
    assert np.mean(np.abs(depth - truth) < 0.002) > 0.99
    plain, _ = read_world(roof_demo, folder / "op02_pre.png")  # no lens: the image as it is
    assert np.array_equal(plain, read_rgb(folder / "op02_pre.png"))


def test_pddl_on_a_distorted_world_sees_what_the_pinhole_one_does(roof_demo, tmp_path, capsys):
    from vsl.cli.main import main

    folder = distorted(roof_demo, tmp_path / "lens", BARREL)
    facts = []
    for demo in (roof_demo, folder):
        out = tmp_path / f"pddl-{demo.name}"
        assert main(["pddl", str(demo), "--world", str(demo / "op02_pre.png"), "--world-depth",
                     str(demo / "op02_pre_depth.png"), "--out", str(out), "--json", str(out / "p.json")]) == 0
        facts.append(json.loads((out / "p.json").read_text()))
    assert facts[0]["init"] == facts[1]["init"] and facts[0]["goal"] == facts[1]["goal"]
    assert not facts[1]["missing"]


def _with(roof_demo, tmp_path, change):
    folder = tmp_path / "bad"
    shutil.copytree(roof_demo, folder)
    manifest = _manifest(folder)
    change(manifest["calibration"]["intrinsics"])
    _write_manifest(folder, manifest)
    return folder


@pytest.mark.parametrize("change, says", [
    (lambda k: k.update(distortion=[-0.2, 0.05, 0.0]), "distortion: expected OpenCV's [k1, k2, p1, p2] or "
                                                       "[k1, k2, p1, p2, k3], got 3 values"),
    (lambda k: k.update(distortion="barrel"), "distortion: expected OpenCV's [k1, k2, p1, p2]"),
    (lambda k: k.update(distortion=[-0.2, float("nan"), 0, 0]), "distortion: k2 must be a finite number, got nan"),
    (lambda k: k.update(distortion=[-0.2, 0.05, True, 0]), "distortion: p1 must be a finite number, got True"),
    (lambda k: k.update(distortion={"k1": -0.2, "k2": 0.1, "p1": 0}), "distortion.p2: missing"),
    (lambda k: k.update(distortion={"k1": -0.2, "k2": 0, "p1": 0, "p2": 0, "k4": 1}), "distortion.k4: unknown key"),
    (lambda k: k.update(distortion=[-3.0, 0, 0, 0]), "the radial distortion folds the image over"),
    (lambda k: k.update(distortion=[20.0, 0, 0, 0]), "scales the image corners by"),
    (lambda k: k.update(distortion=[-0.2, 0, 0, 0], cx=2000.0), "intrinsics.cx: 2000 px is outside the 1280 px image"),
    (lambda k: k.update(distortion=[-0.2, 0, 0, 0], fy=1.0), "intrinsics.fy: 1 px is no focal length"),
    (lambda k: k.update(k1=-0.2), "intrinsics.k1: unknown key"),
])
def test_bad_coefficients_are_one_line_naming_the_file(roof_demo, tmp_path, change, says):
    folder = _with(roof_demo, tmp_path, change)
    with pytest.raises(DemonstrationError) as info:
        load_demonstration(folder)
    message = str(info.value)
    assert says in message and message.startswith(f"{folder / 'demo.json'}: calibration.intrinsics"), message
    assert "\n" not in message


def test_zero_coefficients_and_the_dict_form(roof_demo, tmp_path):
    zero = load_demonstration(_with(roof_demo, tmp_path, lambda k: k.update(distortion=[0, 0, 0, 0, 0])))
    assert zero.lens is None
    assert np.array_equal(zero.operations[0].pre.rgb, read_rgb(roof_demo / "op01_pre.png"))
    named = dict(zip(("k1", "k2", "p1", "p2"), BARREL))
    shutil.rmtree(tmp_path / "bad")
    assert load_demonstration(_with(roof_demo, tmp_path, lambda k: k.update(distortion=named))).lens.coefficients \
        == BARREL


def test_a_calibration_of_undistorted_pixels_carries_no_distortion(roof_demo):
    d = _manifest(roof_demo)["calibration"]
    d["intrinsics"]["distortion"] = list(BARREL)
    with pytest.raises(CalibrationError, match="learned.json: calibration.intrinsics.distortion: this calibration "
                                               "is of undistorted images"):
        Calibration.from_dict(d, "learned.json: calibration")
