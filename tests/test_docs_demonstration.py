"""docs/demonstration-folder.md against the loader: the page's hand-written folder, drawn as
photographs by a scripted camera (tests/photos.py), is read by ``vsl learn``, which finds both
moves; the page's calibration block loads; every key the loader reads is on the page."""

import json
import math
import re
from pathlib import Path

import cv2
import numpy as np

from photos import Camera, CardPose, _table_texture, card_face, photograph, random_shot, slot
from vsl.cli.main import main

ROOT = Path(__file__).resolve().parents[1]
PAGE = (ROOT / "docs" / "demonstration-folder.md").read_text(encoding="utf-8")


def json_blocks() -> list[str]:
    return re.findall(r"```json\n(.*?)```", PAGE, re.S)


def straight_down_camera() -> Camera:
    """1000 px per metre, image right +x, image up +y, centred on the table's origin: the table
    point (x, y) is the pixel (639.5 + 1000 x, 479.5 - 1000 y)."""
    K = np.array([[1000.0, 0, 639.5], [0, 1000.0, 479.5], [0, 0, 1]])
    return Camera(K, np.diag([1.0, -1.0, -1.0]), np.array([0.0, 0.0, 1.0]), (1280, 960))


def test_the_hand_written_folder_is_read_and_both_moves_are_learned(tmp_path, capsys):
    manifest = json.loads(json_blocks()[0])
    camera = straight_down_camera()
    # the page's point pairs are what this camera sees of the table points
    seen = cv2.perspectiveTransform(np.array(manifest["calibration"]["table_points"]).reshape(-1, 1, 2),
                                    camera.plane_homography(0.0)).reshape(-1, 2)
    assert np.allclose(seen, manifest["calibration"]["image_points"], atol=1e-6)

    rng = np.random.default_rng(5)
    faces = [card_face(letter, rng) for letter in "KR"]
    table = _table_texture(rng)
    start = [CardPose(0.05, 0.12, math.radians(35)), CardPose(0.20, 0.02, math.radians(-60))]
    moved = [slot(0), start[1]]
    done = [slot(0), slot(1)]
    folder = tmp_path / "demo"
    folder.mkdir()
    for name, poses in (("start.png", start), ("first-card-moved.png", moved), ("second-card-moved.png", done)):
        image = photograph(camera, table, faces, poses, random_shot(rng), rng)
        cv2.imwrite(str(folder / name), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
    (folder / "demo.json").write_text(json_blocks()[0], encoding="utf-8")

    assert main(["learn", str(folder)]) == 0
    assert "learned 2 operations" in capsys.readouterr().out
    summary = json.loads((folder / "summary.json").read_text())
    assert sorted(p.name for p in (folder / "overlays").iterdir()) == ["op01.png", "op02.png"]
    for op, before, after in zip(summary["operations"], start, done):
        for found, truth in ((op["pick"], before), (op["place"], after)):
            assert math.hypot(found["x"] - truth.x, found["y"] - truth.y) < 0.004, (found, truth)
        turn = math.degrees(after.yaw - before.yaw)
        assert abs((op["rotation_deg"] - turn + 180) % 360 - 180) < 3, (op["rotation_deg"], turn)


def test_the_calibration_block_loads_with_its_lens():
    from vsl.camera.lens import read_calibration

    block = json.loads("{" + json_blocks()[1] + "}")
    calibration, lens = read_calibration(block["calibration"], "calibration")
    assert lens is not None and lens.coefficients == (-0.12, 0.03, 0.0, 0.0)
    assert calibration.intrinsics.width == 640 and len(calibration.image_points) == 4


def test_every_key_the_loader_reads_is_on_the_page():
    source = "\n".join((ROOT / f).read_text(encoding="utf-8") for f in (
        "vsl/learning/demonstration.py", "vsl/camera/calibration.py", "vsl/camera/lens.py"))
    read = set(re.findall(r'data\.get\("(\w+)"', source))  # demo.json's optional keys, as the loader reads them
    assert {"format", "depth_unit", "operations", "source"} <= read
    read |= {"calibration", "pre", "post", "pre_depth", "post_depth", "image_points", "table_points", "intrinsics",
             "distortion", "fx", "fy", "cx", "cy", "width", "height", "fiducials"}
    assert not [k for k in sorted(read) if f"`{k}`" not in PAGE]
