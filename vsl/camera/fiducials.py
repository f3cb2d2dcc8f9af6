"""Fiducial markers: ArUco squares lying flat on the table at known positions.

Each marker's four corners are found in a camera image and paired with their known
table positions; the pairs give the image -> table calibration, so the robot can
calibrate itself from one picture.

A marker is laid on the table with its image's "up" pointing to +y and its
"right" to +x (turned by ``Marker.yaw`` counter-clockwise, if given). ``Marker.size``
is the side of the black square only (its black border included); the white quiet
zone around it, needed for detection, is extra.

A layout printed on one sheet (:mod:`vsl.camera.sheet`, ``vsl markers``) carries the
sheet's outline (:class:`Sheet`): the table frame is then the sheet's, and every image
is calibrated from the markers it shows (:mod:`vsl.camera.markers`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np

from vsl.camera.calibration import Calibration
from vsl.errors import CalibrationError
from vsl.records import Intrinsics


def aruco_dictionary(name: str) -> "cv2.aruco.Dictionary":
    code = getattr(cv2.aruco, name, None) if isinstance(name, str) and name.startswith("DICT_") else None
    if not isinstance(code, int):
        raise CalibrationError(f"unknown ArUco dictionary {name!r} (expected a name such as 'DICT_4X4_50')")
    return cv2.aruco.getPredefinedDictionary(code)


#: an image must show this many of a printed sheet's markers whole
SHEET_MIN_MARKERS = 4


def _finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class Marker:
    """One marker: ArUco ``id``, centre ``(x, y)`` on the table and side ``size`` (metres);
    ``yaw`` (radians, counter-clockwise) turns the marker's "up" away from +y."""

    id: int
    x: float
    y: float
    size: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.id, int) or isinstance(self.id, bool) or self.id < 0:
            raise CalibrationError(f"marker id must be a non-negative integer, got {self.id!r}")
        if not (_finite(self.x) and _finite(self.y)):
            raise CalibrationError(f"marker {self.id}: position must be finite numbers, got ({self.x!r}, {self.y!r})")
        if not _finite(self.size) or self.size <= 0:
            raise CalibrationError(f"marker {self.id}: size must be a positive number of metres, got {self.size!r}")
        if not _finite(self.yaw):
            raise CalibrationError(f"marker {self.id}: yaw must be a finite number of radians, got {self.yaw!r}")

    def table_corners(self) -> np.ndarray:
        """(4, 2) table corners of the black square in ArUco order: top-left, top-right,
        bottom-right, bottom-left of the marker image (image-up is +y, turned by ``yaw``)."""
        h = self.size / 2.0
        square = np.array([[-h, h], [h, h], [h, -h], [-h, -h]])
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return square @ np.array([[c, s], [-s, c]]) + [self.x, self.y]

    def to_dict(self) -> dict:
        d = {"id": self.id, "x": self.x, "y": self.y, "size": self.size}
        if self.yaw:
            d["yaw"] = self.yaw
        return d


@dataclass(frozen=True)
class Sheet:
    """The printed sheet a layout's markers are on: its ``paper`` and its ``outline`` (4, 2)
    in table metres (the table frame is the sheet's)."""

    paper: str
    outline: tuple[tuple[float, float], ...]

    def __post_init__(self) -> None:
        outline = tuple((float(x), float(y)) for x, y in self.outline)
        if len(outline) < 3 or not all(_finite(v) for p in outline for v in p):
            raise CalibrationError(f"a sheet's outline needs at least 3 corners of finite numbers, got {self.outline!r}")
        object.__setattr__(self, "outline", outline)

    def polygon(self) -> np.ndarray:
        return np.array(self.outline, dtype=float)

    def to_dict(self) -> dict:
        return {"paper": self.paper, "outline": [list(p) for p in self.outline]}


@dataclass(frozen=True)
class FiducialLayout:
    """The markers on the table and the ArUco ``dictionary`` (an OpenCV name) they come from;
    ``sheet``, for markers printed on one sheet, the sheet they are on."""

    dictionary: str = "DICT_4X4_50"
    markers: tuple[Marker, ...] = ()
    sheet: Sheet | None = None

    def __post_init__(self) -> None:
        markers = tuple(self.markers)
        object.__setattr__(self, "markers", markers)
        size = aruco_dictionary(self.dictionary).bytesList.shape[0]
        if not markers:
            raise CalibrationError("a fiducial layout needs at least one marker")
        for m in markers:
            if not isinstance(m, Marker):
                raise CalibrationError(f"layout markers must be Marker values, got {type(m).__name__}")
        ids = [m.id for m in markers]
        for m in markers:
            if ids.count(m.id) > 1:
                raise CalibrationError(f"fiducial layout lists marker id {m.id} more than once")
            if m.id >= size:
                raise CalibrationError(f"marker id {m.id} is not in {self.dictionary} (ids 0..{size - 1})")
        if self.sheet is not None and len(markers) < SHEET_MIN_MARKERS:
            raise CalibrationError(f"a marker sheet needs at least {SHEET_MIN_MARKERS} markers, this one has "
                                   f"{len(markers)}")

    @property
    def min_markers(self) -> int:
        """How many of its markers an image must show: 4 of a printed sheet (16 corners, so that
        one marker that is wrongly found shows), 2 of the simulator's table fiducials."""
        return SHEET_MIN_MARKERS if self.sheet is not None else 2

    @property
    def ids(self) -> list[int]:
        return [m.id for m in self.markers]

    def marker(self, marker_id: int) -> Marker:
        """The marker with ArUco id ``marker_id``."""
        for m in self.markers:
            if m.id == marker_id:
                return m
        raise CalibrationError(f"marker id {marker_id} is not in the fiducial layout (ids {self.ids})")

    def marker_image(self, marker_id: int, pixels: int, quiet_zone: float = 0.25) -> np.ndarray:
        """RGB uint8 picture of a marker to print or texture onto the table.

        ``pixels`` is the side of the black square in pixels (a multiple of the
        dictionary's bits + 2, e.g. 6 for 4x4, keeps the cells even). A white quiet
        zone of ``round(quiet_zone * pixels)`` pixels surrounds it on each side, so
        the whole picture covers ``size * (1 + 2 * quiet_zone)`` of table.
        """
        marker = self.marker(marker_id)
        dictionary = aruco_dictionary(self.dictionary)
        cells = dictionary.markerSize + 2
        if not isinstance(pixels, int) or pixels < cells:
            raise CalibrationError(f"marker image needs at least {cells} pixels per side, got {pixels!r}")
        if not _finite(quiet_zone) or quiet_zone < 0:
            raise CalibrationError(f"quiet zone must be a non-negative fraction, got {quiet_zone!r}")
        grey = cv2.aruco.generateImageMarker(dictionary, marker.id, pixels, borderBits=1)
        pad = round(quiet_zone * pixels)
        grey = cv2.copyMakeBorder(grey, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
        return cv2.cvtColor(grey, cv2.COLOR_GRAY2RGB)

    def to_dict(self) -> dict:
        d: dict = {"dictionary": self.dictionary, "markers": [m.to_dict() for m in self.markers]}
        if self.sheet is not None:
            d["sheet"] = self.sheet.to_dict()
        return d

    @classmethod
    def from_dict(cls, d: Any, source: str = "fiducials") -> "FiducialLayout":
        """Inverse of :meth:`to_dict`; errors name ``source`` and the offending key."""
        if not isinstance(d, dict):
            raise CalibrationError(f"{source}: expected a mapping, got {type(d).__name__}")
        dictionary = d.get("dictionary", "DICT_4X4_50")
        if not isinstance(dictionary, str):
            raise CalibrationError(f"{source}.dictionary: expected an ArUco dictionary name, got {dictionary!r}")
        if "markers" not in d:
            raise CalibrationError(f"{source}.markers: missing")
        if not isinstance(d["markers"], list):
            raise CalibrationError(f"{source}.markers: expected a list of markers")
        markers = []
        for i, m in enumerate(d["markers"]):
            where = f"{source}.markers[{i}]"
            if not isinstance(m, dict):
                raise CalibrationError(f"{where}: expected a mapping with id, x, y, size")
            for key in ("id", "x", "y", "size", "yaw"):
                if key not in m:
                    if key == "yaw":
                        continue
                    raise CalibrationError(f"{where}.{key}: missing")
                if not _finite(m[key]) or (key == "id" and m[key] != int(m[key])):
                    raise CalibrationError(f"{where}.{key}: expected a {'whole' if key == 'id' else 'finite'} "
                                           f"number, got {m[key]!r}")
            try:
                markers.append(Marker(int(m["id"]), float(m["x"]), float(m["y"]), float(m["size"]),
                                      float(m.get("yaw", 0.0))))
            except CalibrationError as e:
                raise CalibrationError(f"{where}: {e}") from None
        sheet = None
        if d.get("sheet") is not None:
            s = d["sheet"]
            if not isinstance(s, dict) or not isinstance(s.get("paper"), str) or not isinstance(s.get("outline"), list):
                raise CalibrationError(f"{source}.sheet: expected a mapping with paper and outline")
            try:
                sheet = Sheet(s["paper"], tuple(tuple(p) for p in s["outline"]))
            except (TypeError, ValueError, CalibrationError):
                raise CalibrationError(f"{source}.sheet.outline: expected a list of [x, y] corners") from None
        try:
            return cls(dictionary, tuple(markers), sheet)
        except CalibrationError as e:
            raise CalibrationError(f"{source}: {e}") from None


def default_layout() -> FiducialLayout:
    """Four 5 cm markers, ids 0..3, near the corners of a 0.76 x 0.56 m area centred at the origin."""
    centres = [(-0.33, -0.235), (0.33, -0.235), (0.33, 0.235), (-0.33, 0.235)]
    return FiducialLayout("DICT_4X4_50", tuple(Marker(i, x, y, 0.05) for i, (x, y) in enumerate(centres)))


def find_markers(rgb: np.ndarray, layout: FiducialLayout) -> dict[int, np.ndarray]:
    """The layout's markers an image shows whole: id -> its (4, 2) image corners in ArUco
    order, refined to sub-pixel accuracy. Marker ids not in the layout are ignored; one seen
    twice raises :class:`CalibrationError`."""
    image = np.asarray(rgb)
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or (image.ndim == 3 and image.shape[2] not in (3, 4)):
        raise CalibrationError(f"fiducial detection needs an RGB or grey uint8 image, got {image.dtype} {image.shape}")
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY if image.shape[2] == 3 else cv2.COLOR_RGBA2GRAY)
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_SUBPIX
    detector = cv2.aruco.ArucoDetector(aruco_dictionary(layout.dictionary), params)
    corners, ids, _ = detector.detectMarkers(image)
    found: dict[int, np.ndarray] = {}
    wanted = set(layout.ids)
    for c, i in zip(corners, [] if ids is None else [int(v) for v in ids.ravel()]):
        if i not in wanted:
            continue
        if i in found:
            raise CalibrationError(f"fiducial marker id {i} appears more than once in the image")
        found[i] = np.asarray(c, dtype=float).reshape(4, 2)
    return found


def detect_fiducials(rgb: np.ndarray, layout: FiducialLayout) -> tuple[np.ndarray, np.ndarray]:
    """Find the layout's markers in an image.

    Returns ``(image_points, table_points)``, both (4K, 2): the four corners of
    each of the K markers found, in layout order, then ArUco corner order. Marker
    ids not in the layout are ignored. Corners are refined to sub-pixel accuracy.
    Raises :class:`CalibrationError` if fewer than 2 markers are found, or if a
    marker id is seen twice.
    """
    found = find_markers(rgb, layout)
    seen = [m for m in layout.markers if m.id in found]
    if len(seen) < 2:
        raise CalibrationError(
            f"found {len(seen)} of {len(layout.markers)} fiducial markers (ids {[m.id for m in seen]}); "
            "need at least 2")
    image_points = np.concatenate([found[m.id] for m in seen])
    table_points = np.concatenate([m.table_corners() for m in seen])
    return image_points, table_points


def calibrate(rgb: np.ndarray, layout: FiducialLayout, intrinsics: Intrinsics | None = None) -> Calibration:
    """The calibration given by the layout's markers found in ``rgb``."""
    image_points, table_points = detect_fiducials(rgb, layout)
    return Calibration(image_points, table_points, intrinsics)
