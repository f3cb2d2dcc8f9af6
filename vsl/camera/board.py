"""A camera's intrinsics and lens distortion, measured from photographs of a ChArUco board.

A ChArUco board is a chessboard whose white squares hold ArUco markers: the markers say
which chessboard corner is which, so a photograph that shows only part of the board, or
shows it at a steep angle, still gives every corner it shows with its place on the board.
:func:`calibrate_lens` finds the corners in each photograph (``cv2.aruco.CharucoDetector``)
and fits the pinhole intrinsics and OpenCV's distortion ``k1, k2, p1, p2`` (and ``k3`` if
asked) to all of them (``cv2.calibrateCameraExtended``). It refuses, in one line, photos in
which the board is found too rarely to calibrate, a fit whose RMS reprojection error is
above :data:`MAX_RMS_PX`, and one whose photos leave the focal length uncertain by more
than :data:`MAX_FOCAL_UNCERTAINTY`.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from vsl.camera.calibration import is_finite_number
from vsl.camera.fiducials import aruco_dictionary
from vsl.camera.lens import lens_from_intrinsics
from vsl.camera.sheet import MARGIN_MM, PAPERS, draw_text, mm_to_px
from vsl.errors import CalibrationError, VslError
from vsl.records import Intrinsics

FORMAT = "vsl-charuco/1"
#: at least this many photographs must show the board (each adds 6 unknowns of its pose)
MIN_VIEWS = 5
#: a photograph showing fewer of the board's inner corners than this is not counted as a view
MIN_CORNERS = 8
#: a fit whose reprojection error (RMS over all corners) is above this is refused (pixels)
MAX_RMS_PX = 1.0
#: a fit whose focal length is this uncertain (one standard deviation, relative) is refused
MAX_FOCAL_UNCERTAINTY = 0.01
COEFFICIENT_NAMES = ("k1", "k2", "p1", "p2", "k3")


@dataclass(frozen=True)
class CharucoSpec:
    """A ChArUco board: ``squares`` (columns, rows), the squares' and markers' sides (mm)."""

    squares: tuple[int, int] = (7, 5)
    square_mm: float = 30.0
    marker_mm: float = 22.0
    dictionary: str = "DICT_4X4_50"

    def __post_init__(self) -> None:
        cols, rows = self.squares
        if not all(isinstance(n, int) and n >= 3 for n in (cols, rows)):
            raise VslError(f"a ChArUco board needs at least 3x3 squares, got {cols}x{rows}")
        for name, v in (("square", self.square_mm), ("marker", self.marker_mm)):
            if not is_finite_number(v) or v <= 0:
                raise VslError(f"the board's {name} side must be a positive number of millimetres, got {v!r}")
        if self.marker_mm >= self.square_mm:
            raise VslError(f"the markers ({self.marker_mm:g} mm) must be smaller than the squares "
                           f"({self.square_mm:g} mm) they sit in")
        size = aruco_dictionary(self.dictionary).bytesList.shape[0]
        if cols * rows // 2 > size:
            raise VslError(f"a {cols}x{rows} board has {cols * rows // 2} markers; {self.dictionary} has {size}")

    def board(self) -> "cv2.aruco.CharucoBoard":
        return cv2.aruco.CharucoBoard(self.squares, self.square_mm, self.marker_mm, aruco_dictionary(self.dictionary))

    @property
    def corners(self) -> int:
        """Its inner chessboard corners, the points a photograph can show."""
        return (self.squares[0] - 1) * (self.squares[1] - 1)

    def describe(self) -> str:
        return (f"ChArUco {self.squares[0]}x{self.squares[1]}, {self.square_mm:g} mm squares, "
                f"{self.marker_mm:g} mm markers, {self.dictionary}")

    def options(self) -> str:
        return (f"--board charuco --squares {self.squares[0]}x{self.squares[1]} --square-mm {self.square_mm:g} "
                f"--marker-mm {self.marker_mm:g}" + ("" if self.dictionary == "DICT_4X4_50" else
                                                     f" --dictionary {self.dictionary}"))


def draw_board(spec: CharucoSpec, paper: str = "a4", dpi: float = 300.0) -> np.ndarray:
    """The board at true scale, centred on a landscape sheet of ``paper``, as grey uint8."""
    w, h = PAPERS[paper]
    cols, rows = spec.squares
    bw, bh = cols * spec.square_mm, rows * spec.square_mm
    if bw > w - 2 * MARGIN_MM or bh > h - 2 * MARGIN_MM - 8:
        raise VslError(f"a {bw:g} x {bh:g} mm board does not fit on {paper} paper ({w:g} x {h:g} mm, "
                       f"{MARGIN_MM:g} mm margins): use fewer or smaller squares")
    img = np.full((mm_to_px(h, dpi), mm_to_px(w, dpi)), 255, np.uint8)
    c0, r0 = mm_to_px((w - bw) / 2, dpi), mm_to_px((h - bh) / 2 - 4, dpi)
    c1, r1 = mm_to_px((w + bw) / 2, dpi), mm_to_px((h + bh) / 2 - 4, dpi)
    img[r0:r1, c0:c1] = spec.board().generateImage((c1 - c0, r1 - r0), marginSize=0, borderBits=1)
    y_text = -bh / 2 - 4 - 5
    draw_text(img, spec.describe() + "; print at actual size (100 %)", 0, y_text, 2.8, dpi, (w, h))
    draw_text(img, "vsl calibrate PHOTOS... " + spec.options(), 0, y_text - 5, 2.8, dpi, (w, h))
    return img


def board_json(spec: CharucoSpec, paper: str, dpi: float) -> dict:
    return {"format": FORMAT, "board": "charuco", "squares": list(spec.squares), "square_mm": spec.square_mm,
            "marker_mm": spec.marker_mm, "dictionary": spec.dictionary, "paper": paper, "dpi": dpi,
            "calibrate": "vsl calibrate PHOTOS... " + spec.options()}


# ---------------------------------------------------------------------------- measuring

@dataclass(frozen=True)
class LensCalibration:
    """What :func:`calibrate_lens` measured: the intrinsics, the distortion ``(k1, k2, p1, p2[,
    k3])``, the RMS reprojection error (px), one standard deviation of each (``std``, by name),
    and which photos it used."""

    intrinsics: Intrinsics
    distortion: tuple[float, ...]
    rms: float
    std: dict
    used: tuple[str, ...]
    corners: int
    skipped: tuple[tuple[str, str], ...]  # (photo, why) of those that were not used

    def to_dict(self) -> dict:
        """The ``intrinsics`` block of a ``demo.json``'s calibration, distortion included."""
        return {**self.intrinsics.to_dict(), "distortion": [float(c) for c in self.distortion]}


def find_board(grey: np.ndarray, spec: CharucoSpec, board=None) -> tuple[np.ndarray, np.ndarray]:
    """The board's inner corners a photograph shows: board points (N, 3) in mm and image
    pixels (N, 2); N = 0 where the board is not found."""
    board = board or spec.board()
    corners, ids, _, _ = cv2.aruco.CharucoDetector(board).detectBoard(grey)
    if ids is None or len(ids) == 0:
        return np.zeros((0, 3)), np.zeros((0, 2))
    obj, img = board.matchImagePoints(corners, ids)
    return np.asarray(obj, float).reshape(-1, 3), np.asarray(img, float).reshape(-1, 2)


def _views(photos: list[tuple[str, np.ndarray]], spec: CharucoSpec):
    board = spec.board()
    size = None
    used, skipped, objects, images = [], [], [], []
    for name, image in photos:
        grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
        here = (grey.shape[1], grey.shape[0])
        if size is None:
            size = here
        elif here != size:
            raise CalibrationError(f"{name} is {here[0]}x{here[1]}, {used[0] if used else photos[0][0]} is "
                                   f"{size[0]}x{size[1]}: photos of one camera at one resolution are needed")
        obj, img = find_board(grey, spec, board)
        if len(obj) < MIN_CORNERS:
            skipped.append((name, f"{len(obj)} of the board's {spec.corners} corners found (at least "
                                  f"{MIN_CORNERS} are needed)"))
            continue
        if _collinear(obj):
            skipped.append((name, "the corners found lie on one line"))
            continue
        used.append(name)
        objects.append(obj.astype(np.float32))
        images.append(img.astype(np.float32).reshape(-1, 1, 2))
    return size, used, skipped, objects, images


def _collinear(obj: np.ndarray) -> bool:
    centred = obj[:, :2] - obj[:, :2].mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    return bool(s[1] < 1e-6 * s[0])


def calibrate_lens(photos: list[tuple[str, np.ndarray]], spec: CharucoSpec, fit_k3: bool = False) -> LensCalibration:
    """Intrinsics and distortion from ``photos`` ((name, RGB or grey image) pairs) of the
    board ``spec``; see the module docstring for what is refused."""
    if not photos:
        raise CalibrationError("no photos of the board given")
    size, used, skipped, objects, images = _views(photos, spec)
    if not used:
        raise CalibrationError(f"the board ({spec.describe()}) was not found in any of the {len(photos)} photos; "
                               "are its squares, their side and the markers' side those of the printed board?")
    if len(used) < MIN_VIEWS:
        raise CalibrationError(f"the board was found in {len(used)} of {len(photos)} photos; at least {MIN_VIEWS} "
                               "views are needed, the board tilted a different way in each")
    flags = 0 if fit_k3 else cv2.CALIB_FIX_K3
    criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-12)
    rms, k, dist, _, _, std_in, _, _ = cv2.calibrateCameraExtended(objects, images, size, np.eye(3), np.zeros(5),
                                                                   flags=flags, criteria=criteria)
    dist = np.asarray(dist, float).ravel()
    coefficients = tuple(float(c) for c in dist[:5 if fit_k3 else 4])
    std_in = np.asarray(std_in, float).ravel()
    names = ("fx", "fy", "cx", "cy") + COEFFICIENT_NAMES[:len(coefficients)]
    std = {n: float(std_in[i]) for i, n in enumerate(names)}
    intrinsics = Intrinsics(float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2]), size[0], size[1])
    if rms > MAX_RMS_PX:
        raise CalibrationError(f"RMS reprojection error {rms:.2f} px is above {MAX_RMS_PX:g} px: blurred photos, a "
                               "board that is not flat, photos of more than one camera or zoom, or a lens this model "
                               "does not describe" + ("" if fit_k3 else " (try --k3)"))
    worst = max(std["fx"] / intrinsics.fx, std["fy"] / intrinsics.fy)
    if not worst <= MAX_FOCAL_UNCERTAINTY:
        raise CalibrationError(f"the {len(used)} views leave the focal length uncertain by {100 * worst:.1f} % "
                               f"(at most {100 * MAX_FOCAL_UNCERTAINTY:g} %): photograph the board tilted "
                               "by 20-40 degrees towards each side, and at the image's corners")
    lens_from_intrinsics(intrinsics, list(coefficients), "the measured distortion")  # one that can be undone
    return LensCalibration(intrinsics, coefficients, float(rms), std, tuple(used),
                           int(sum(len(o) for o in objects)), tuple(skipped))


__all__ = ["CharucoSpec", "LensCalibration", "board_json", "calibrate_lens", "draw_board", "find_board"]
