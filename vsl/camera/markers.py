"""Calibration from a printed marker sheet: every image calibrated from the markers it shows.

:func:`calibrate_from_markers` is a plain function of one image: it finds the layout's
markers that the image shows whole, pairs their corners with the corners' places on the
sheet, leaves out a marker that disagrees with the others (one found at the wrong place, or
whose corners a hand half covers), and fits the homography. The table frame is the sheet's
(:mod:`vsl.camera.sheet`). At least :attr:`~vsl.camera.fiducials.FiducialLayout.min_markers`
markers (4 of a sheet) must be left; otherwise it raises, in one line, how many were found
in which image.

The part of the table the robot watches (the calibration's workspace) is given, or else it
is what the image shows of the table, out to :data:`MAX_REACH_M` from the sheet.

A ``demo.json`` names the layout in its ``calibration`` (:func:`read_marker_entry`):
``{"markers": "markers.json"}`` (a file in the demonstration folder) or the layout inline,
with the camera's ``intrinsics`` (and its lens's ``distortion``) and a ``workspace``
``[xmin, ymin, xmax, ymax]`` in metres in the sheet's frame, both optional.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import cv2
import numpy as np

from vsl.camera.calibration import Calibration, fit_homography, intrinsics_from_dict, map_points, workspace_from
from vsl.camera.fiducials import FiducialLayout, aruco_dictionary, find_markers
from vsl.camera.sheet import layout_from_json, layout_json
from vsl.errors import CalibrationError, VslError
from vsl.paths import read_json
from vsl.records import Intrinsics, Snapshot

if TYPE_CHECKING:
    from vsl.camera.lens import Lens

#: a marker whose corners lie farther than this (mm) from where the other markers' fit puts them
#: is left out as wrongly found (a lens whose distortion is not given puts good markers 0.3-2 mm off)
OUTLIER_MM = 5.0
#: without a given workspace, the table is watched as far as the image shows it, up to this
#: far (m) from the sheet's centre in x and in y
MAX_REACH_M = 1.0
ENTRY_KEYS = ("markers", "intrinsics", "workspace")
EDGE_SAMPLES = 9  # points measured along each edge of a marker
EDGE_REACH_PX = 4.0  # each measured this far across the edge, at most (half a cell, at least)
EDGE_CONTRAST = 20.0  # grey levels between a marker's black and its white margin, at the least


@dataclass(frozen=True)
class MarkerFit:
    """What the markers of one image gave: the ids used, those left out as disagreeing with the
    others, how many the layout has, and the worst corner's distance (mm) from the fit."""

    name: str
    used: tuple[int, ...]
    rejected: tuple[int, ...]
    of: int
    residual_mm: float


def _grey(rgb: np.ndarray) -> np.ndarray:
    image = np.asarray(rgb)
    if image.ndim == 3:
        image = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY if image.shape[2] == 3 else cv2.COLOR_RGBA2GRAY)
    return image.astype(np.float32)


def refine_corners(grey: np.ndarray, corners: np.ndarray, cells: int, lens: "Lens | None" = None) -> np.ndarray:
    """A marker's four corners from its four edges, each a line fitted to where the image crosses
    halfway between the black border and the white margin across the edge (an edge blurred by the
    lens and the sensor keeps its halfway point, where a corner detector's corner is pulled inside
    the black square). ``corners`` (4, 2) are ArUco's, ``cells`` the marker's side in cells (its
    bits and border). With ``lens``, the edge points are undistorted before the lines are fitted,
    and so are the corners returned; where an edge cannot be measured, the given corner is kept."""
    side = float(np.mean(np.linalg.norm(np.roll(corners, -1, axis=0) - corners, axis=1)))
    reach = min(0.45 * side / cells, EDGE_REACH_PX)
    if reach < 1.0:
        return corners if lens is None else lens.undistort_points(corners)
    centre = corners.mean(axis=0)
    t = np.linspace(0.2, 0.8, EDGE_SAMPLES)
    s = np.arange(-reach, reach + 1e-9, 0.25)
    lines = []
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        d = (b - a) / np.linalg.norm(b - a)
        n = np.array([d[1], -d[0]])
        n = n if np.dot((a + b) / 2 - centre, n) > 0 else -n  # outward
        base = a[None, :] + t[:, None] * (b - a)[None, :]
        pts = base[:, None, :] + s[None, :, None] * n[None, None, :]
        prof = cv2.remap(grey, pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32), cv2.INTER_LINEAR,
                         borderMode=cv2.BORDER_REPLICATE)
        k = max(2, len(s) // 6)
        dark, light = prof[:, :k].mean(axis=1), prof[:, -k:].mean(axis=1)
        found: list[np.ndarray] = []
        for j in range(len(t)):
            if light[j] - dark[j] < EDGE_CONTRAST:
                continue
            above = np.nonzero(prof[j] >= (dark[j] + light[j]) / 2)[0]
            if not len(above) or above[0] == 0:
                continue
            q = above[0]
            f = ((dark[j] + light[j]) / 2 - prof[j, q - 1]) / max(prof[j, q] - prof[j, q - 1], 1e-6)
            found.append(base[j] + (s[q - 1] + f * (s[q] - s[q - 1])) * n)
        if len(found) < EDGE_SAMPLES // 2 + 1:
            return corners if lens is None else lens.undistort_points(corners)
        edge = np.array(found) if lens is None else lens.undistort_points(np.array(found))
        mean = edge.mean(axis=0)
        _, _, vt = np.linalg.svd(edge - mean)
        lines.append((mean, vt[0]))
    out = []
    for i in range(4):  # corner i is where edge i-1 (from corner i-1) meets edge i
        (p, u), (q, v) = lines[i - 1], lines[i]
        m = np.column_stack([u, -v])
        if abs(np.linalg.det(m)) < 1e-6:
            return corners if lens is None else lens.undistort_points(corners)
        a, _ = np.linalg.solve(m, q - p)
        out.append(p + a * u)
    return np.array(out)


def _leave_one_out(image: dict[int, np.ndarray], table: dict[int, np.ndarray]) -> dict[int, float]:
    """For each marker, how far (mm) its corners lie from where the other markers' fit puts them."""
    out = {}
    for i in image:
        others = [j for j in image if j != i]
        h = fit_homography(np.concatenate([image[j] for j in others]), np.concatenate([table[j] for j in others]))
        out[i] = 1000.0 * float(np.linalg.norm(map_points(h, image[i]) - table[i], axis=1).max())
    return out


def _consistent(image: dict[int, np.ndarray], table: dict[int, np.ndarray], need: int, name: str) -> list[int]:
    """The markers to leave out: one at a time, the one that disagrees most with the others' fit,
    while it disagrees by more than :data:`OUTLIER_MM`. Raises where that would leave fewer than
    ``need`` that agree."""
    kept = dict(image)
    rejected: list[int] = []
    while len(kept) >= 4:
        errors = _leave_one_out(kept, table)
        worst = max(errors, key=errors.__getitem__)
        if errors[worst] <= OUTLIER_MM:
            break
        if len(kept) <= need:
            raise CalibrationError(
                f"the markers found in {name} disagree with each other (marker {worst} is {errors[worst]:.0f} mm off "
                "where the others put it): is the sheet flat and whole, and the lens's distortion given?")
        rejected.append(worst)
        del kept[worst]
    return rejected


def seen_workspace(homography: np.ndarray, size: tuple[int, int], centre: np.ndarray,
                   reach: float = MAX_REACH_M) -> tuple[float, float, float, float]:
    """The table rectangle (metres, whole millimetres) an image of ``size`` shows, through the
    image -> table ``homography``, clipped to ``reach`` around ``centre`` (a table point the
    image shows); the part of the image's border that looks above the horizon is left out."""
    w, h = size
    t = np.linspace(0.0, 1.0, 17)
    u = np.concatenate([t * w, np.full_like(t, w), (1 - t) * w, np.zeros_like(t)]) - 0.5
    v = np.concatenate([np.zeros_like(t), t * h, np.full_like(t, h), (1 - t) * h]) - 0.5
    p = np.column_stack([u, v, np.ones_like(u)]) @ homography.T
    seen = np.linalg.solve(homography, np.append(centre, 1.0))
    ahead = p[:, 2] * (homography @ (seen / seen[2]))[2] > 0  # on the table, not above the horizon
    xy = p[ahead, :2] / p[ahead, 2:3]
    lo = np.maximum(xy.min(axis=0), centre - reach) if len(xy) else centre - reach
    hi = np.minimum(xy.max(axis=0), centre + reach) if len(xy) else centre + reach
    lo, hi = np.floor(lo * 1000) / 1000, np.ceil(hi * 1000) / 1000
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def calibrate_from_markers(rgb: np.ndarray, layout: FiducialLayout, lens: "Lens | None" = None, *,
                           intrinsics: Intrinsics | None = None, name: str = "the image",
                           workspace: tuple[float, float, float, float] | None = None) -> Calibration:
    """The calibration of one image from the layout's markers it shows; see the module docstring.

    ``rgb`` is the image as the camera gave it: with ``lens``, the marker corners found are
    undistorted with it (the calibration is of the undistorted image, with ``lens.intrinsics``);
    without, the image is taken to be undistorted already, and ``intrinsics`` (optional) are
    its camera's. ``name`` names the image in the error."""
    return fit_markers(rgb, layout, lens, intrinsics=intrinsics, name=name, workspace=workspace)[0]


def fit_markers(rgb: np.ndarray, layout: FiducialLayout, lens: "Lens | None" = None, *,
                intrinsics: Intrinsics | None = None, name: str = "the image",
                workspace: tuple[float, float, float, float] | None = None) -> tuple[Calibration, MarkerFit]:
    """:func:`calibrate_from_markers` and what it found (:class:`MarkerFit`)."""
    found = find_markers(rgb, layout)
    if lens is not None:
        if (rgb.shape[1], rgb.shape[0]) != lens.size:
            raise CalibrationError(f"{name}: {rgb.shape[1]}x{rgb.shape[0]}, but the lens's camera takes "
                                   f"{lens.size[0]}x{lens.size[1]} images")
        intrinsics = lens.intrinsics
    grey, cells = _grey(rgb), aruco_dictionary(layout.dictionary).markerSize + 2
    image = {m.id: refine_corners(grey, found[m.id], cells, lens) for m in layout.markers if m.id in found}
    table = {m.id: m.table_corners() for m in layout.markers}
    need = layout.min_markers
    if len(image) < need:
        raise CalibrationError(f"{len(image)} of {len(layout.markers)} markers found in {name}; at least {need} "
                               "are needed")
    rejected = _consistent(image, table, need, name)
    used = [i for i in image if i not in rejected]
    if len(used) < need:
        raise CalibrationError(f"{len(used)} of {len(layout.markers)} markers found in {name}; at least {need} "
                               "are needed")
    image_points = np.concatenate([image[i] for i in used])
    table_points = np.concatenate([table[i] for i in used])
    h = fit_homography(image_points, table_points, labels=("image", "table"))
    if workspace is None:
        workspace = seen_workspace(h, (rgb.shape[1], rgb.shape[0]), table_points.mean(axis=0))
    try:
        calibration = Calibration(image_points, table_points, intrinsics, workspace)
    except CalibrationError as e:
        raise CalibrationError(f"{name}: {e}") from None
    residual = float(calibration.residuals_mm().max())
    return calibration, MarkerFit(name, tuple(used), tuple(rejected), len(layout.markers), residual)


def snapshot_name(snapshot: Snapshot) -> str:
    """The file a camera frame was read from (its name), or "the camera image"."""
    path = getattr(snapshot, "rgb_path", None)
    return Path(path).name if path is not None else "the camera image"


@dataclass
class MarkerCalibrator:
    """Calibrates every image from the printed markers it shows (a calibrator, as
    :mod:`vsl.camera.calibrators`). ``lens``: the images are the raw ones of that lens; without,
    they are undistorted already. ``fits`` keeps what each image showed, in order."""

    layout: FiducialLayout
    intrinsics: Intrinsics | None = None
    workspace: tuple[float, float, float, float] | None = None
    lens: "Lens | None" = None
    fits: list[MarkerFit] = field(default_factory=list, repr=False)

    def __call__(self, snapshot: Snapshot) -> Calibration:
        calibration, fit = fit_markers(snapshot.rgb, self.layout, self.lens,
                                       intrinsics=snapshot.intrinsics or self.intrinsics,
                                       name=snapshot_name(snapshot), workspace=self.workspace)
        self.fits.append(fit)
        return calibration

    def to_dict(self) -> dict:
        """The ``calibration`` entry of a ``demo.json`` of the undistorted images, layout inline."""
        d: dict = {"markers": layout_json(self.layout)}
        if self.intrinsics is not None:
            d["intrinsics"] = self.intrinsics.to_dict()
        if self.workspace is not None:
            d["workspace"] = list(self.workspace)
        return d


def read_marker_entry(d: dict, source: str, folder: str | os.PathLike | None
                      ) -> tuple[FiducialLayout, Intrinsics | None, tuple | None]:
    """The layout, intrinsics (without distortion, which the caller reads) and workspace of a
    ``demo.json``'s ``calibration`` that names a marker layout."""
    unknown = sorted(set(d) - set(ENTRY_KEYS))
    if unknown:
        also = " (give markers or image_points and table_points, not both)" if "image_points" in unknown else ""
        raise CalibrationError(f"{source}.{unknown[0]}: unknown key with markers{also}; expected "
                               f"{', '.join(ENTRY_KEYS)}")
    value = d["markers"]
    if isinstance(value, str):
        if not value or Path(value).is_absolute() or ".." in Path(value).parts:
            raise CalibrationError(f"{source}.markers: expected a file name inside the folder, got {value!r}")
        path = Path(folder or ".") / value
        if not path.exists():
            raise CalibrationError(f"{path}: no such marker layout (vsl markers writes markers.json)")
        try:
            value = read_json(path, "marker layout")  # bounded in size and depth, a byte-order mark taken
        except VslError as e:
            raise CalibrationError(f"not a marker layout: {e}") from None
        layout = layout_from_json(value, str(path))
    else:
        layout = layout_from_json(value, f"{source}.markers")
    intrinsics = None
    if "intrinsics" in d:
        plain = {k: v for k, v in d["intrinsics"].items() if k != "distortion"} if isinstance(d["intrinsics"], dict) \
            else d["intrinsics"]
        intrinsics = intrinsics_from_dict(plain, f"{source}.intrinsics")
    workspace = workspace_from(d["workspace"], f"{source}.workspace") if "workspace" in d else None
    return layout, intrinsics, workspace


__all__ = ["MarkerCalibrator", "MarkerFit", "calibrate_from_markers", "fit_markers", "read_marker_entry",
           "seen_workspace", "snapshot_name"]
