"""Every image calibrated from the printed marker sheet it shows (vsl.camera.markers), on
photo-like frames of the sheet vsl markers draws (tests/marker_photos.py), through a lens."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import cv2
import numpy as np
import pytest
from marker_photos import moved, scattered, sheet_card_demonstration, slot
from photos import BARREL, pose_errors

from vsl.camera.lens import folder_lens
from vsl.camera.markers import calibrate_from_markers, fit_markers
from vsl.camera.sheet import layout_from_json
from vsl.errors import CalibrationError, DemonstrationError
from vsl.io import read_rgb


@pytest.fixture(scope="module")
def lens_set(tmp_path_factory):
    """Four cards through a barrel lens, calibrated from the sheet alone."""
    return sheet_card_demonstration(tmp_path_factory.mktemp("sheet") / "set", 0, distortion=BARREL)


def _layout(card_set):
    return layout_from_json(json.loads((card_set.folder / "markers.json").read_text()), "markers.json")


def _error_mm(card_set, calibration, camera=None) -> float:
    """The worst distance (mm) between where the calibration puts image points and where they are,
    over the cards' part of the table (up to 0.6 m from the sheet)."""
    gx, gy = np.meshgrid(np.linspace(-0.33, 0.05, 9), np.linspace(-0.19, 0.25, 9))
    world = np.column_stack([gx.ravel(), gy.ravel(), np.ones(gx.size)])
    table = (world @ np.linalg.inv(card_set.sheet.to_world()).T)[:, :2]
    pixels = cv2.perspectiveTransform(table.reshape(-1, 1, 2), card_set.homography(camera)).reshape(-1, 2)
    return 1000 * float(np.abs(calibration.image_to_table(pixels) - table).max())


def test_a_raw_frame_and_its_lens_or_the_undistorted_frame_give_the_true_homography(lens_set):
    layout, lens = _layout(lens_set), folder_lens(lens_set.folder)
    raw = read_rgb(lens_set.folder / "op02_post.png")
    from_raw = calibrate_from_markers(raw, layout, lens, name="op02_post.png")
    from_undistorted = calibrate_from_markers(lens.undistort_rgb(raw), layout, intrinsics=lens.intrinsics)
    assert from_raw.intrinsics == lens.intrinsics
    for calibration in (from_raw, from_undistorted):
        assert _error_mm(lens_set, calibration) < 0.5
        assert calibration.residuals_mm().max() < 0.3
    # the table the image shows is the workspace: the cards lie in it
    x0, y0, x1, y1 = from_raw.workspace
    for t in lens_set.truth:
        for pose in (t["pre"], t["post"]):
            assert x0 < pose.x < x1 and y0 < pose.y < y1


def test_markers_covered_by_a_hand_are_done_without_and_too_few_is_one_line(lens_set):
    layout, lens = _layout(lens_set), folder_lens(lens_set.folder)
    rng = np.random.default_rng(5)
    poses = scattered(rng, 4)
    seen = len(lens_set.in_view(lens_set.camera))
    four = lens_set.photo(poses, rng, markers_left=4)
    calibration, fit = fit_markers(four, layout, lens, name="four.png")
    assert len(fit.used) == 4 and seen > 4 and _error_mm(lens_set, calibration) < 2.0
    three = lens_set.photo(poses, rng, markers_left=3)
    with pytest.raises(CalibrationError) as e:
        calibrate_from_markers(three, layout, lens, name="op02_post.png")
    assert str(e.value) == f"3 of {len(layout.markers)} markers found in op02_post.png; at least 4 are needed"


def test_a_marker_found_where_the_layout_does_not_put_it_is_left_out(lens_set):
    data = json.loads((lens_set.folder / "markers.json").read_text())
    shifted = next(m for m in data["markers"] if m["id"] in lens_set.in_view(lens_set.camera))
    shifted["corners_mm"] = [[x + 25.0, y] for x, y in shifted["corners_mm"]]  # a second sheet's marker, elsewhere
    layout, lens = layout_from_json(data, "markers.json"), folder_lens(lens_set.folder)
    calibration, fit = fit_markers(read_rgb(lens_set.folder / "op01_pre.png"), layout, lens)
    assert fit.rejected == (shifted["id"],)
    assert _error_mm(lens_set, calibration) < 0.5


def test_a_camera_held_in_a_hand_is_calibrated_anew_in_every_frame(lens_set):
    layout, lens = _layout(lens_set), folder_lens(lens_set.folder)
    rng = np.random.default_rng(11)
    for _ in range(2):
        camera = moved(lens_set.camera, rng, 0.03, 1.5)
        image = lens_set.photo([slot(k) for k in range(4)], rng, camera)
        assert _error_mm(lens_set, calibrate_from_markers(image, layout, lens), camera) < 0.5


def test_a_card_far_from_the_nadir_is_learned_where_it_lies_by_a_camera_held_in_a_hand(tmp_path):
    """Set 5 of tests/marker_sets.py, the camera held in a hand: its first card lies so far from
    the nadir that 3.5 mm of thickness moves its top by 1.7 mm, and how its outline changed had
    said 5 +- 2.3 mm (it is 1.5). Its outlines at the pick and the place, found from its edges,
    say 1.5-2 mm: every pick and place within 1.5 mm (2.15 mm at worst before)."""
    import vsl

    card_set = sheet_card_demonstration(tmp_path / "set", 5, 4, distortion=BARREL, handheld=True)
    mm, deg = pose_errors(card_set, vsl.learn_folder(tmp_path / "set"))
    assert mm <= 1.5 and deg <= 1.0, (mm, deg)


@pytest.fixture(scope="module")
def saved(lens_set):
    """``vsl learn SET --save DIR`` on the set: the folder and what it printed."""
    from contextlib import redirect_stdout
    from io import StringIO

    from vsl.cli.main import main

    save, out = lens_set.folder.parent / "learned", StringIO()
    with redirect_stdout(out):
        assert main(["learn", str(lens_set.folder), "--save", str(save)]) == 0
    return save, out.getvalue()


def test_learned_from_the_markers_alone_through_a_lens(lens_set, saved):
    """vsl learn on the set: the calibration of every image, and the picks and places (the flat
    cards' heights are learning's, not the calibration's)."""
    from vsl.learning.task import LearnedTask

    save, out = saved
    line = next(line for line in out.splitlines() if line.startswith("calibrated each of 8 images"))
    found = re.search(r"^calibrated each of 8 images from the markers it shows \(\d+( to \d+)? of 10\): .* "
                      r"(\d+\.\d\d) mm at most", line)
    assert found and float(found.group(2)) < 0.3, line
    learned = LearnedTask.load(save)
    mm, deg = pose_errors(lens_set, learned)
    assert mm <= 2.0 and deg <= 1.0, (mm, deg)
    assert learned.fiducials is not None and learned.fiducials.sheet is not None
    assert learned.lens is not None and learned.lens.coefficients == tuple(BARREL)  # kept for new photos


def test_reproduction_calibrates_each_view_from_its_markers(lens_set, saved):
    from vsl.camera.markers import MarkerCalibrator
    from vsl.learning.task import LearnedTask
    from vsl.records import Snapshot

    learned = LearnedTask.load(saved[0])
    calibrator = learned.calibrator()
    assert isinstance(calibrator, MarkerCalibrator)
    rng = np.random.default_rng(8)
    camera = moved(lens_set.camera, rng)
    view = learned.lens.undistort_rgb(lens_set.photo([slot(k) for k in range(4)], rng, camera))
    assert _error_mm(lens_set, calibrator(Snapshot(view)), camera) < 0.5
    hidden = learned.lens.undistort_rgb(lens_set.photo(scattered(rng, 4), rng, camera, markers_left=2))
    with pytest.raises(CalibrationError, match="^2 of 10 markers found in the camera image; at least 4 are needed$"):
        calibrator(Snapshot(hidden))


def test_pddl_from_a_photo_by_the_camera_moved_a_little_plans_the_moves_left(lens_set, saved, tmp_path, capsys):
    from vsl.cli.main import main

    rng = np.random.default_rng(21)
    photo, _ = lens_set.world_photo(2, rng, moved(lens_set.camera, rng))
    cv2.imwrite(str(tmp_path / "world.png"), cv2.cvtColor(photo, cv2.COLOR_RGB2BGR))
    assert main(["pddl", str(saved[0]), "--world", str(tmp_path / "world.png"), "--out", str(tmp_path / "pddl")]) == 0
    capsys.readouterr()
    assert main(["plan", str(tmp_path / "pddl" / "domain.pddl"), str(tmp_path / "pddl" / "problem.pddl"),
                 "--timeout", "120"]) == 0
    assert len(capsys.readouterr().out.splitlines()) == 2  # the two cards not yet in their slots


def test_the_calibration_entry_names_what_is_wrong(lens_set, tmp_path):
    from vsl.learning.demonstration import load_demonstration

    folder = tmp_path / "set"
    shutil.copytree(lens_set.folder, folder, ignore=shutil.ignore_patterns("learned*"))
    manifest = json.loads((folder / "demo.json").read_text())

    def load_with(calibration):
        (folder / "demo.json").write_text(json.dumps({**manifest, "calibration": calibration}))
        return load_demonstration(folder)

    inline = load_with({**manifest["calibration"], "markers": json.loads((folder / "markers.json").read_text())})
    assert inline.markers is not None and len(inline.markers.markers) == 10
    with pytest.raises(DemonstrationError, match=r"calibration.image_points: unknown key with markers \(give "
                                                 r"markers or image_points and table_points, not both\)"):
        load_with({**manifest["calibration"], "image_points": [[0, 0]] * 4})
    with pytest.raises(DemonstrationError, match="sheet.json: no such marker layout"):
        load_with({**manifest["calibration"], "markers": "sheet.json"})
    with pytest.raises(DemonstrationError, match="calibration.markers: expected a file name inside the folder"):
        load_with({**manifest["calibration"], "markers": "../markers.json"})
    with pytest.raises(DemonstrationError, match=r"calibration.workspace: expected \[xmin, ymin, xmax, ymax\]"):
        load_with({**manifest["calibration"], "workspace": [0, 0, 1]})
    given = load_with({**manifest["calibration"], "workspace": [-0.5, -0.6, 0.2, 0.1]})
    assert given.calibration.workspace == (-0.5, -0.6, 0.2, 0.1)
    (folder / "huge.json").write_bytes(b"[" + b" " * (2 << 20) + b"]")  # read with a size bound, not whole
    with pytest.raises(DemonstrationError, match="not a marker layout: .*huge.json"):
        load_with({**manifest["calibration"], "markers": "huge.json"})


def test_a_saved_demonstration_keeps_its_markers(lens_set, tmp_path):
    from vsl.learning.demonstration import load_demonstration, save_demonstration

    demo = load_demonstration(lens_set.folder)
    again = load_demonstration(save_demonstration(tmp_path / "copy", demo))
    assert again.markers is not None and again.lens is None  # its images are the undistorted ones now
    a, b = demo.calibration_of(demo.operations[2].post), again.calibration_of(again.operations[2].post)
    assert _error_mm(lens_set, b) < 0.5 and np.allclose(a.homography, b.homography, atol=1e-3)


def _vsl() -> str:
    exe = shutil.which("vsl", path=os.path.dirname(sys.executable))
    assert exe is not None, "the vsl console script is installed beside this Python"
    return exe


def test_the_installed_vsl_refuses_a_frame_with_three_markers_in_one_line(tmp_path):
    card_set = sheet_card_demonstration(tmp_path / "set", 4, n_cards=2, distortion=BARREL,
                                        hand={"op02_post": 3})
    run = subprocess.run([_vsl(), "learn", str(card_set.folder)], capture_output=True, text=True, timeout=600)
    assert run.returncode == 1
    assert run.stderr == "vsl: error: 3 of 10 markers found in op02_post.png; at least 4 are needed\n"
    rng = np.random.default_rng(3)
    photo, _ = card_set.world_photo(0, rng, markers_left=2)
    cv2.imwrite(str(tmp_path / "world.png"), cv2.cvtColor(photo, cv2.COLOR_RGB2BGR))
    manifest = json.loads((card_set.folder / "demo.json").read_text())
    manifest["operations"] = manifest["operations"][:1]  # the frames it can learn from
    (card_set.folder / "demo.json").write_text(json.dumps(manifest))
    run = subprocess.run([_vsl(), "pddl", str(card_set.folder), "--world", str(tmp_path / "world.png"), "--out",
                          str(tmp_path / "pddl")], capture_output=True, text=True, timeout=600)
    assert run.returncode == 1
    assert run.stderr == "vsl: error: 2 of 10 markers found in world.png; at least 4 are needed\n"
    assert not (tmp_path / "pddl" / "problem.pddl").exists()


@pytest.mark.slow
def test_twenty_sets_through_a_lens_from_the_markers_alone():
    from marker_sets import main

    assert main(["--sets", "20", "--lens", "every"]) == 0
