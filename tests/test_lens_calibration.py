"""vsl calibrate: intrinsics and distortion from photos of the ChArUco board vsl markers draws,
photographed by tests/board_photos.py at 12 poses through a known lens."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from board_photos import board_photos
from marker_photos import sheet_card_demonstration

from vsl.cli.main import main

TRUE_DISTORTION = np.array([-0.22, 0.07, 0.001, -0.001])


@pytest.fixture(scope="module")
def board(tmp_path_factory):
    return board_photos(tmp_path_factory.mktemp("board"), 0, n=12, distortion=TRUE_DISTORTION)


def _numbers(line: str) -> list[float]:
    return [float(v) for v in re.findall(r"-?\d+\.\d+", line)]


def test_the_intrinsics_come_back_within_a_percent_and_the_distortion_as_well_as_opencv_can(board, tmp_path,
                                                                                           capsys):
    out = tmp_path / "intrinsics.json"
    assert main(["calibrate", *map(str, board.paths), "--board", "charuco", "--squares", "7x5", "--square-mm", "30",
                 "--marker-mm", "22", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert "found in 12 of 12 photos" in lines[0]
    rms = _numbers(next(line for line in lines if line.startswith("RMS reprojection error")))[0]
    assert 0 < rms < 0.3
    block = json.loads(out.read_text())
    K = board.K
    for key, true in (("fx", K[0, 0]), ("fy", K[1, 1]), ("cx", K[0, 2]), ("cy", K[1, 2])):
        assert abs(block[key] - true) <= 0.01 * true, (key, block[key], true)
    assert (block["width"], block["height"]) == board.size
    # the coefficients are as close to the lens's as OpenCV's own uncertainty on these images says
    # they can be (three of its standard deviations, which the command prints)
    spread = _numbers(next(line for line in lines if line.startswith("distortion")).split("standard deviations")[1])
    assert np.all(np.abs(np.array(block["distortion"]) - TRUE_DISTORTION) <= 3 * np.array(spread))
    assert np.all(np.abs(np.array(block["distortion"]) - TRUE_DISTORTION) <= [0.01, 0.02, 5e-4, 5e-4])


def test_the_block_written_is_the_one_demo_json_takes(board, tmp_path, capsys):
    from vsl.learning.demonstration import load_demonstration

    out = tmp_path / "intrinsics.json"
    assert main(["calibrate", *map(str, board.paths[:8]), "--out", str(out)]) == 0
    card_set = sheet_card_demonstration(tmp_path / "demo", 1, n_cards=1, size=board.size, distortion=TRUE_DISTORTION)
    manifest = json.loads((card_set.folder / "demo.json").read_text())
    manifest["calibration"]["intrinsics"] = json.loads(out.read_text())
    (card_set.folder / "demo.json").write_text(json.dumps(manifest))
    demo = load_demonstration(card_set.folder)
    assert demo.lens is not None and np.allclose(demo.lens.coefficients, TRUE_DISTORTION, atol=0.02)


def test_too_few_views_is_one_line(board, capsys):
    assert main(["calibrate", *map(str, board.paths[:3])]) == 1
    err = capsys.readouterr().err
    assert err == ("vsl: error: the board was found in 3 of 3 photos; at least 5 views are needed, the board tilted "
                   "a different way in each\n")


def test_photos_without_the_board_are_one_line(tmp_path, board, capsys):
    card_set = sheet_card_demonstration(tmp_path / "demo", 2, n_cards=1)  # photos of a marker sheet, no board
    photos = sorted(map(str, card_set.folder.glob("op*.png")))
    assert main(["calibrate", *photos]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(
        "vsl: error: the board (ChArUco 7x5, 30 mm squares, 22 mm markers, DICT_4X4_50) was not found in any of "
        "the 2 photos")
    # the board photographed, but described wrongly: its markers are not where a 5x7 board has them
    assert main(["calibrate", *map(str, board.paths), "--squares", "5x7"]) == 1
    assert "was not found in any of the 12 photos" in capsys.readouterr().err


def test_photos_of_two_cameras_are_refused(board, tmp_path, capsys):
    import cv2

    small = tmp_path / "small.png"
    cv2.imwrite(str(small), cv2.resize(cv2.imread(str(board.paths[0])), (640, 480)))
    assert main(["calibrate", *map(str, board.paths[:5]), str(small)]) == 1
    assert "small.png is 640x480" in capsys.readouterr().err


def test_photos_that_no_one_lens_explains_are_refused_above_a_pixel(board, tmp_path, capsys):
    """Half the photos through the barrel lens, half through a pincushion one of the same camera
    matrix and resolution (two zooms, say): no one lens fits both, and the fit says so."""
    other = board_photos(tmp_path / "other", 0, n=6, distortion=np.array([0.25, -0.05, 0.0, 0.0]))
    assert main(["calibrate", *map(str, board.paths[:6]), *map(str, other.paths)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and re.match(r"vsl: error: RMS reprojection error \d+\.\d\d px is above 1 px: ", err)
