"""vsl markers: a sheet of markers (and a ChArUco board) at true scale, and its markers.json."""

from __future__ import annotations

import json
import re
import struct

import cv2
import numpy as np
import pytest

from vsl.camera.sheet import SheetDesign, layout_from_json, sheet_json
from vsl.cli.main import main
from vsl.errors import CalibrationError


def _detect(png, dictionary=cv2.aruco.DICT_4X4_50):
    grey = cv2.imread(str(png), cv2.IMREAD_GRAYSCALE)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    corners, ids, _ = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(dictionary), params).detectMarkers(grey)
    return grey, {int(i): c.reshape(4, 2) for c, i in zip(corners, ids.ravel())}


def _black_square_sides(grey, corners):
    """The black square's width and height (px), counted along the rows and columns through its middle."""
    c = corners.mean(axis=0).round().astype(int)
    row, col = grey[c[1]] < 128, grey[:, c[0]] < 128
    lo, hi = corners.min(axis=0).astype(int) - 3, corners.max(axis=0).astype(int) + 4
    return int(np.ptp(row[lo[0]:hi[0]].nonzero()[0])) + 1, int(np.ptp(col[lo[1]:hi[1]].nonzero()[0])) + 1


def _media_box_mm(pdf):
    box = re.search(rb"/MediaBox\s*\[\s*([\d.]+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)\s*\]", pdf.read_bytes())
    x0, y0, x1, y1 = (float(v) for v in box.groups())
    return (x1 - x0) * 25.4 / 72, (y1 - y0) * 25.4 / 72


def _png_dpi(png):
    data = png.read_bytes()
    i = data.index(b"pHYs")
    x, y, unit = struct.unpack(">IIB", data[i + 4:i + 13])
    assert unit == 1
    return x * 0.0254, y * 0.0254


@pytest.mark.parametrize("paper, marker_mm", [("a4", 40.0), ("letter", 33.0)])
def test_a_marker_measured_in_the_png_is_the_asked_millimetres_and_the_pdf_is_the_paper(tmp_path, capsys, paper,
                                                                                       marker_mm):
    out = tmp_path / "sheet"
    assert main(["markers", "--out", str(out), "--paper", paper, "--dpi", "300", "--marker-mm", str(marker_mm)]) == 0
    assert "markers.json" in capsys.readouterr().out
    grey, found = _detect(out / "markers.png")
    layout = json.loads((out / "markers.json").read_text())
    assert sorted(found) == [m["id"] for m in layout["markers"]] and len(found) >= 8
    px_per_mm = 300 / 25.4
    for marker in layout["markers"]:
        width, height = _black_square_sides(grey, found[marker["id"]])
        assert abs(width - marker_mm * px_per_mm) <= 1.0 and abs(height - marker_mm * px_per_mm) <= 1.0
        # and where markers.json says: its corners (mm from the sheet's centre, y up) are the detected ones
        corners_mm = np.array(marker["corners_mm"])
        expected = np.column_stack([corners_mm[:, 0] + layout["sheet_mm"][0] / 2,
                                    layout["sheet_mm"][1] / 2 - corners_mm[:, 1]]) * px_per_mm - 0.5
        assert np.abs(found[marker["id"]] - expected).max() < 1.0
    size_mm = (grey.shape[1] / px_per_mm, grey.shape[0] / px_per_mm)
    assert np.allclose(size_mm, layout["sheet_mm"], atol=25.4 / 300)
    assert np.allclose(_media_box_mm(out / "markers.pdf"), size_mm, atol=25.4 / 300)
    assert np.allclose(_png_dpi(out / "markers.png"), 300, atol=0.01)


def test_the_charuco_board_measures_its_squares_and_says_how_to_calibrate(tmp_path, capsys):
    out = tmp_path / "board"
    assert main(["markers", "--out", str(out), "--board", "charuco", "--squares", "7x5", "--square-mm", "30",
                 "--marker-mm", "22"]) == 0
    assert "vsl calibrate PHOTOS... --board charuco --squares 7x5 --square-mm 30 --marker-mm 22" in \
        capsys.readouterr().out
    grey = cv2.imread(str(out / "charuco.png"), cv2.IMREAD_GRAYSCALE)
    board = cv2.aruco.CharucoBoard((7, 5), 30, 22, cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50))
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(grey)
    assert len(ids) == 24
    pts = dict(zip(ids.ravel().tolist(), corners.reshape(-1, 2)))
    steps = [np.linalg.norm(pts[i + 1] - pts[i]) for i in range(24) if (i + 1) % 6 and i + 1 in pts]
    assert np.abs(np.array(steps) - 30 * 300 / 25.4).max() <= 1.0
    assert np.allclose(_media_box_mm(out / "charuco.pdf"), (297, 210), atol=0.1)
    assert json.loads((out / "charuco.json").read_text())["squares"] == [7, 5]


def test_markers_json_reads_back_as_the_layout_and_names_what_is_wrong():
    design = SheetDesign("a4", 40.0)
    data = sheet_json(design, 300)
    layout = layout_from_json(json.loads(json.dumps(data)), "markers.json")
    assert layout.min_markers == 4 and layout.sheet is not None
    for a, b in zip(layout.markers, design.layout().markers):
        assert a.id == b.id and np.allclose(a.table_corners(), b.table_corners(), atol=1e-9)
    bad = json.loads(json.dumps(data))
    bad["markers"][2]["corners_mm"][1][0] += 3.0  # not a square
    with pytest.raises(CalibrationError, match=r"markers.json.markers\[2\]: the corners are no square"):
        layout_from_json(bad, "markers.json")
    with pytest.raises(CalibrationError, match="format is 'vsl-markers/9'"):
        layout_from_json({**data, "format": "vsl-markers/9"}, "markers.json")
    # a marker turned on the table (a layout written by hand) keeps its turn
    turned = json.loads(json.dumps(data))
    c = np.array(turned["markers"][0]["corners_mm"])
    centre, a = c.mean(axis=0), np.radians(30)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    turned["markers"][0]["corners_mm"] = ((c - centre) @ rot.T + centre).tolist()
    m = layout_from_json(turned, "markers.json").markers[0]
    assert np.isclose(m.yaw, a) and np.allclose(m.table_corners() * 1000, (c - centre) @ rot.T + centre)


@pytest.mark.parametrize("argv, says", [
    (["--marker-mm", "90", "--paper", "letter"], "90 mm markers do not fit two to an edge of letter paper"),
    (["--squares", "7x5"], "--squares and --square-mm describe a ChArUco board: give --board charuco too"),
    (["--board", "charuco", "--squares", "10x7"], "does not fit on a4 paper"),
    (["--board", "charuco", "--square-mm", "20", "--marker-mm", "25"], "must be smaller than the squares"),
    (["--dictionary", "DICT_9X9_7"], "unknown ArUco dictionary"),
])
def test_what_cannot_be_printed_is_one_line(tmp_path, capsys, argv, says):
    assert main(["markers", "--out", str(tmp_path / "x"), *argv]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("vsl: error: ") and says in err


def test_a_bad_dpi_is_a_usage_error(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["markers", "--out", str(tmp_path / "x"), "--dpi", "10"])
    assert e.value.code == 2 and "dpi must be from 25 to 2400" in capsys.readouterr().err
