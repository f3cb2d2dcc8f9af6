"""A printable sheet of ArUco markers at true scale, and its layout (``markers.json``).

The sheet is landscape: ``paper`` (A4, 297 x 210 mm, or US letter, 279.4 x 215.9 mm) turned so
its long side runs left to right. Markers of side ``marker_mm`` run along its four edges, a
margin in from the paper's edge that printers leave blank, as many to an edge as fit with at
least half a marker's side of white between two; the middle is left free (a scale bar, the
frame's axes and a line of text are printed there to check the print).

The sheet's frame is the table frame of every demonstration calibrated from it: its origin
is the centre of the sheet, ``x`` runs along the long side to the right as printed, ``y``
towards the top edge as printed, ``z`` out of the paper; ``markers.json`` gives every
marker's corners in millimetres in it, in ArUco order (the top-left, top-right,
bottom-right and bottom-left corner of the marker as printed).

The PNG is drawn with OpenCV alone at ``dpi`` (its pixel grid is the sheet's: pixel column
``c`` covers ``[c, c + 1] * 25.4 / dpi`` mm from the left edge), and carries its resolution
in a ``pHYs`` chunk so that a viewer prints it at actual size. The PDF, one page of the
paper's size with the same picture on it, needs matplotlib.
"""

from __future__ import annotations

import math
import struct
import zlib
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from vsl.camera.calibration import is_finite_number
from vsl.camera.fiducials import FiducialLayout, Marker, Sheet, aruco_dictionary
from vsl.errors import CalibrationError, VslError

FORMAT = "vsl-markers/1"
PAPERS = {"a4": (297.0, 210.0), "letter": (279.4, 215.9)}  # landscape: long side first (mm)
MARGIN_MM = 12.0  # paper edge to the markers' outer edge: printers leave a few mm blank
MIN_DPI, MAX_DPI = 25, 2400  # a pixel of a millimetre at the least
MIN_GAP = 0.5  # white between two markers along an edge, in marker sides
FRAME = {"origin": "the centre of the sheet", "x": "along the long side, to the right as printed",
         "y": "towards the top edge as printed", "z": "out of the paper", "unit": "mm"}


@dataclass(frozen=True)
class SheetDesign:
    """What ``vsl markers`` prints: the paper, the marker side (mm) and the ArUco dictionary."""

    paper: str = "a4"
    marker_mm: float = 40.0
    dictionary: str = "DICT_4X4_50"

    def __post_init__(self) -> None:
        if self.paper not in PAPERS:
            raise VslError(f"unknown paper {self.paper!r} (expected {' or '.join(PAPERS)})")
        aruco_dictionary(self.dictionary)
        w, h = PAPERS[self.paper]
        if not is_finite_number(self.marker_mm) or self.marker_mm <= 0:
            raise VslError(f"marker side must be a positive number of millimetres, got {self.marker_mm!r}")
        biggest = (h - 2 * MARGIN_MM) / (2 + MIN_GAP)
        if self.marker_mm > biggest:
            raise VslError(f"{self.marker_mm:g} mm markers do not fit two to an edge of {self.paper} paper "
                           f"(at most {biggest:.0f} mm)")
        if self.marker_mm < 5:
            raise VslError(f"{self.marker_mm:g} mm markers are too small to be found in a photograph (at least 5 mm)")

    @property
    def size_mm(self) -> tuple[float, float]:
        return PAPERS[self.paper]

    def centres_mm(self) -> list[tuple[float, float]]:
        """Marker centres, counter-clockwise from the bottom-left corner, in the sheet frame."""
        w, h = self.size_mm
        m = self.marker_mm
        ax, ay = w / 2 - MARGIN_MM - m / 2, h / 2 - MARGIN_MM - m / 2  # corner markers' centres

        def along(span: float) -> int:
            return max(2, math.floor(span / ((1 + MIN_GAP) * m)) + 1)

        nx, ny = along(2 * ax), along(2 * ay)
        xs = np.linspace(-ax, ax, nx)
        ys = np.linspace(-ay, ay, ny)
        centres = [(x, -ay) for x in xs] + [(ax, y) for y in ys[1:]]
        centres += [(x, ay) for x in xs[::-1][1:]] + [(-ax, y) for y in ys[::-1][1:-1]]
        return [(round(float(x), 4), round(float(y), 4)) for x, y in centres]

    def layout(self) -> FiducialLayout:
        """The markers on the table, in metres, with the sheet they are printed on."""
        w, h = self.size_mm
        markers = tuple(Marker(i, x / 1000.0, y / 1000.0, self.marker_mm / 1000.0)
                        for i, (x, y) in enumerate(self.centres_mm()))
        outline = ((-w / 2000, -h / 2000), (w / 2000, -h / 2000), (w / 2000, h / 2000), (-w / 2000, h / 2000))
        return FiducialLayout(self.dictionary, markers, Sheet(self.paper, outline))


# ---------------------------------------------------------------------------- drawing

def mm_to_px(mm: float, dpi: float) -> int:
    """The pixel edge nearest ``mm`` from the sheet's left (or top) edge."""
    return int(round(mm * dpi / 25.4))


def draw_text(img: np.ndarray, text: str, x_mm: float, y_mm: float, height_mm: float, dpi: float,
          size_mm: tuple[float, float], centred: bool = True) -> None:
    """Black text whose capitals are ``height_mm`` tall, centred on the sheet point (x, y)."""
    w, h = size_mm
    scale = height_mm * dpi / 25.4 / 22.0  # FONT_HERSHEY_SIMPLEX capitals are about 22 px at scale 1
    thick = max(1, round(scale * 1.6))
    (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)
    col, row = mm_to_px(x_mm + w / 2, dpi), mm_to_px(h / 2 - y_mm, dpi)
    org = (col - tw // 2, row + th // 2) if centred else (col, row + th // 2)
    cv2.putText(img, text, org, cv2.FONT_HERSHEY_SIMPLEX, scale, 0, thick, cv2.LINE_AA)


def _checks(img: np.ndarray, design: SheetDesign, dpi: float) -> None:
    """The middle of the sheet, between the rows of markers: what to print at, the frame's axes
    (as long as there is room, up to 20 mm) and a 100 mm scale bar."""
    w, h = design.size_mm
    top = h / 2 - MARGIN_MM - design.marker_mm - 7  # below the top row's ids
    line = max(1, mm_to_px(0.5, dpi))
    draw_text(img, f"vsl marker sheet  {design.paper.upper()}  {design.dictionary}  markers {design.marker_mm:g} mm",
              0, top - 2, 3.2, dpi, (w, h))
    draw_text(img, "print at actual size (100 %, no fit to page); the bar below must measure 100 mm",
              0, top - 8, 2.6, dpi, (w, h))
    # scale bar: 100 mm with a tick every 10 mm, above the bottom row's ids
    y_bar = -top + 6
    row, x0 = mm_to_px(h / 2 - y_bar, dpi), -50.0
    cv2.rectangle(img, (mm_to_px(w / 2 + x0, dpi), row - line), (mm_to_px(w / 2 + x0 + 100, dpi), row + line), 0, -1)
    for k in range(11):
        col = mm_to_px(w / 2 + x0 + 10 * k, dpi)
        cv2.rectangle(img, (col - line // 2, row - mm_to_px(2 if k % 5 else 4, dpi)), (col + line // 2, row), 0, -1)
    draw_text(img, "100 mm", 0, y_bar - 4, 3, dpi, (w, h))
    # the frame: x and y arrows from the origin, where they clear the text and the bar
    arrow = min(20.0, top - 13, -y_bar - 6)
    if arrow >= 5:
        o = (mm_to_px(w / 2, dpi), mm_to_px(h / 2, dpi))
        for tip, label, at in (((mm_to_px(w / 2 + arrow, dpi), o[1]), "x", (arrow + 3, -3)),
                               ((o[0], mm_to_px(h / 2 - arrow, dpi)), "y", (3, arrow + 3))):
            cv2.arrowedLine(img, o, tip, 0, line, cv2.LINE_AA, tipLength=0.15)
            draw_text(img, label, at[0], at[1], 4, dpi, (w, h))


SUPERSAMPLE = 8  # a marker's edges are drawn to an eighth of a pixel, each edge pixel grey by its coverage


def _paste_marker(img: np.ndarray, dictionary, marker_id: int, corner_mm: tuple[float, float], side_mm: float,
                  dpi: float) -> None:
    """Draw a marker whose top-left corner is ``corner_mm`` from the sheet's left and top edges,
    its edges where they are to within an eighth of a pixel (not rounded to whole pixels)."""
    scale = dpi / 25.4 * SUPERSAMPLE
    left, top = corner_mm[0] * dpi / 25.4, corner_mm[1] * dpi / 25.4
    c0, r0 = int(np.floor(left)) - 1, int(np.floor(top)) - 1
    n = int(np.ceil(side_mm * dpi / 25.4)) + 3
    fine = np.full((n * SUPERSAMPLE, n * SUPERSAMPLE), 255, np.uint8)
    a, b = round((left - c0) * SUPERSAMPLE), round((top - r0) * SUPERSAMPLE)
    k = round(side_mm * scale)
    fine[b:b + k, a:a + k] = cv2.aruco.generateImageMarker(dictionary, marker_id, k, borderBits=1)
    coarse = cv2.resize(fine, (n, n), interpolation=cv2.INTER_AREA)
    img[r0:r0 + n, c0:c0 + n] = np.minimum(img[r0:r0 + n, c0:c0 + n], coarse)


def draw_sheet(design: SheetDesign, dpi: float = 300.0) -> np.ndarray:
    """The sheet as a grey uint8 image at ``dpi``: white paper, the markers, the checks."""
    if not is_finite_number(dpi) or not MIN_DPI <= dpi <= MAX_DPI:
        raise VslError(f"dpi must be a number from {MIN_DPI} to {MAX_DPI}, got {dpi!r}")
    w, h = design.size_mm
    img = np.full((mm_to_px(h, dpi), mm_to_px(w, dpi)), 255, np.uint8)
    dictionary = aruco_dictionary(design.dictionary)
    half = design.marker_mm / 2
    for marker, (x, y) in zip(design.layout().markers, design.centres_mm()):
        _paste_marker(img, dictionary, marker.id, (x - half + w / 2, h / 2 - y - half), design.marker_mm, dpi)
        # the id, small, on the inner side of the marker
        inward = -1 if y > 0 else 1
        draw_text(img, str(marker.id), x, y + inward * (half + 3.5), 2.5, dpi, (w, h))
    _checks(img, design, dpi)
    return img


def _mm(points: np.ndarray) -> list[list[float]]:
    return [[round(1000 * float(x), 4) + 0.0, round(1000 * float(y), 4) + 0.0] for x, y in points]


def layout_json(layout: FiducialLayout) -> dict:
    """A sheet's layout in the form of ``markers.json`` (what :func:`layout_from_json` reads)."""
    if layout.sheet is None:
        raise VslError("only the layout of a printed sheet is written as a markers.json")
    return {"format": FORMAT, "dictionary": layout.dictionary, "paper": layout.sheet.paper, "frame": FRAME,
            "outline_mm": _mm(layout.sheet.polygon()),
            "markers": [{"id": m.id, "corners_mm": _mm(m.table_corners())} for m in layout.markers]}


def sheet_json(design: SheetDesign, dpi: float) -> dict:
    """``markers.json``: the dictionary, the sheet and its frame, each marker's corners (mm)."""
    d = layout_json(design.layout())
    return {"format": FORMAT, "dictionary": design.dictionary, "paper": design.paper,
            "sheet_mm": list(design.size_mm), "dpi": dpi, "marker_mm": design.marker_mm,
            **{k: v for k, v in d.items() if k not in ("format", "dictionary", "paper")}}


# ---------------------------------------------------------------------------- reading

#: a marker's corners may be this far (mm) from the square they are taken for
SQUARE_TOLERANCE_MM = 0.05


def _corners(value: Any, where: str) -> np.ndarray:
    if (not isinstance(value, list) or len(value) != 4 or not all(
            isinstance(p, list) and len(p) == 2 and all(is_finite_number(c) for c in p) for p in value)):
        raise CalibrationError(f"{where}: expected 4 [x, y] corners in millimetres")
    return np.array(value, dtype=float)


def _marker(corners: np.ndarray, marker_id: int, where: str) -> Marker:
    """The square marker whose ArUco-ordered corners (mm) these are."""
    centre = corners.mean(axis=0)
    top = corners[1] - corners[0]  # top-left to top-right: the marker's "right"
    side = float(np.mean(np.linalg.norm(np.roll(corners, -1, axis=0) - corners, axis=1)))
    if side <= 0:
        raise CalibrationError(f"{where}: the corners coincide")
    marker = Marker(marker_id, float(centre[0]) / 1000, float(centre[1]) / 1000, side / 1000,
                    math.atan2(float(top[1]), float(top[0])))
    miss = float(np.abs(1000 * marker.table_corners() - corners).max())
    if miss > SQUARE_TOLERANCE_MM:
        raise CalibrationError(f"{where}: the corners are no square in ArUco order (top-left, top-right, "
                               f"bottom-right, bottom-left; {miss:.2f} mm off one)")
    return marker


def layout_from_json(d: Any, source: str) -> FiducialLayout:
    """The layout of a ``markers.json`` (read, or inline in a ``demo.json``); errors name ``source``."""
    if not isinstance(d, dict):
        raise CalibrationError(f"{source}: expected a marker layout (the contents of markers.json)")
    if d.get("format") != FORMAT:
        raise CalibrationError(f"{source}: format is {d.get('format')!r}, this version reads {FORMAT!r}")
    dictionary = d.get("dictionary")
    if not isinstance(dictionary, str):
        raise CalibrationError(f"{source}.dictionary: expected an ArUco dictionary name, got {dictionary!r}")
    entries = d.get("markers")
    if not isinstance(entries, list) or not entries:
        raise CalibrationError(f"{source}.markers: expected a non-empty list of markers")
    markers = []
    for i, m in enumerate(entries):
        where = f"{source}.markers[{i}]"
        if not isinstance(m, dict) or "id" not in m or "corners_mm" not in m:
            raise CalibrationError(f"{where}: expected a mapping with id and corners_mm")
        if not is_finite_number(m["id"]) or m["id"] != int(m["id"]):
            raise CalibrationError(f"{where}.id: expected a whole number, got {m['id']!r}")
        markers.append(_marker(_corners(m["corners_mm"], f"{where}.corners_mm"), int(m["id"]), where))
    outline = d.get("outline_mm")
    if (not isinstance(outline, list) or len(outline) < 3 or not all(
            isinstance(p, list) and len(p) == 2 and all(is_finite_number(c) for c in p) for p in outline)):
        raise CalibrationError(f"{source}.outline_mm: expected the sheet's corners as [x, y] in millimetres")
    paper = d.get("paper")
    paper = paper if isinstance(paper, str) else "custom"
    try:
        return FiducialLayout(dictionary, tuple(markers), Sheet(paper, tuple((x / 1000, y / 1000) for x, y in outline)))
    except CalibrationError as e:
        raise CalibrationError(f"{source}: {e}") from None


# ---------------------------------------------------------------------------- files

def png_bytes(image: np.ndarray, dpi: float) -> bytes:
    """``image`` as PNG bytes that say their resolution (a ``pHYs`` chunk, pixels per metre)."""
    ok, encoded = cv2.imencode(".png", image)
    if not ok:
        raise VslError("could not encode the sheet as PNG")
    data = encoded.tobytes()
    per_metre = int(round(dpi / 0.0254))
    body = b"pHYs" + struct.pack(">IIB", per_metre, per_metre, 1)
    chunk = struct.pack(">I", 9) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)
    end_of_header = 8 + 8 + 13 + 4  # signature, IHDR length and type, its 13 bytes, its CRC
    return data[:end_of_header] + chunk + data[end_of_header:]


def pdf_bytes(image: np.ndarray, size_mm: tuple[float, float], dpi: float) -> bytes:
    """One page of ``size_mm`` with ``image`` filling it, unresampled (needs matplotlib)."""
    import io

    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise VslError("the PDF needs matplotlib (pip install -e '.[plots]'); the PNG was written") from None
    w, h = size_mm
    fig = Figure(figsize=(w / 25.4, h / 25.4))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(image, cmap="gray", vmin=0, vmax=255, interpolation="none", extent=(0, w, 0, h), aspect="auto")
    ax.set_axis_off()
    buf = io.BytesIO()
    fig.savefig(buf, format="pdf", dpi=dpi, metadata={"Creator": "vsl markers", "Producer": None})
    return buf.getvalue()


__all__ = ["FORMAT", "PAPERS", "SheetDesign", "draw_sheet", "layout_from_json", "layout_json", "pdf_bytes",
           "png_bytes", "sheet_json"]
