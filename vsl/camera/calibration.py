"""Image-to-table calibration: point pairs and the homography T they determine.

The camera pose, heights from depth and parallax correction are in
:mod:`vsl.camera.pose`; the table canvas and rectification in :mod:`vsl.camera.rectification`.

Symbols used throughout:

- ``(u, v)``: image pixel coordinates, ``u`` = column (right), ``v`` = row (down),
  origin at the centre of the top-left pixel (the OpenCV convention).
- ``(x, y)``: table coordinates in metres; the table surface is ``z = 0``, ``z`` up.
- ``H``: the 3x3 homography image -> table, ``[x, y, 1] ~ H [u, v, 1]`` (the
  paper's coordinate transformation matrix ``T``, section 4.4.1). ``G = H^-1``
  maps table -> image.
- ``K``: the pinhole intrinsics matrix; ``R, t``: the camera pose, table -> camera,
  ``X_cam = R X_table + t``.

``H`` is fitted from point pairs by the normalised direct linear transform
(Hartley & Zisserman, *Multiple View Geometry*, Algorithm 4.2): an SVD of the
``2N x 9`` system built from the pairs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from vsl.camera.pose import CameraPose, pose_from_homography
from vsl.errors import CalibrationError
from vsl.records import Intrinsics

#: Points whose spread across their main direction is below this fraction of the
#: spread along it are treated as lying on one line.
COLLINEAR_TOLERANCE = 1e-3
#: Two points closer than this fraction of the points' mean spread are duplicates.
DUPLICATE_TOLERANCE = 1e-6
#: A normalised homography with a larger condition number is treated as singular.
MAX_CONDITION = 1e8
#: If the second-smallest singular value of the normalised DLT system is below this
#: fraction of the largest, the point pairs admit more than one homography.
UNIQUENESS_TOLERANCE = 1e-7


# --------------------------------------------------------------------------- fitting

def _as_points(points: Any, what: str) -> np.ndarray:
    try:
        a = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise CalibrationError(f"{what} must be numbers in an (N, 2) array") from None
    if a.ndim != 2 or a.shape[1] != 2:
        raise CalibrationError(f"{what} must be an (N, 2) array, got shape {a.shape}")
    return a


def _normaliser(points: np.ndarray) -> np.ndarray:
    """Similarity moving ``points`` to their centroid and scaling their mean distance to sqrt(2)."""
    centre = points.mean(axis=0)
    mean_distance = np.linalg.norm(points - centre, axis=1).mean()
    s = math.sqrt(2.0) / mean_distance
    return np.array([[s, 0.0, -s * centre[0]], [0.0, s, -s * centre[1]], [0.0, 0.0, 1.0]])


def _apply(m: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply a 3x3 projective matrix to (N, 2) points."""
    p = points @ m[:, :2].T + m[:, 2]
    return p[:, :2] / p[:, 2:3]


def _check_duplicates(points: np.ndarray, what: str) -> None:
    """``points`` are normalised (mean distance sqrt(2)), so the tolerance is scale-free."""
    n = len(points)
    tol = DUPLICATE_TOLERANCE * math.sqrt(2.0)
    if n <= 500:
        d = np.linalg.norm(points[:, None, :] - points[None, :, :], axis=2)
        d[np.tril_indices(n)] = np.inf
        close = np.argwhere(d < tol)
        if len(close):
            i, j = close[0]
            raise CalibrationError(f"duplicate calibration points: {what} points {i} and {j} coincide")
    else:
        keys = np.round(points / tol).astype(np.int64)
        _, first, counts = np.unique(keys, axis=0, return_index=True, return_counts=True)
        if (counts > 1).any():
            k = first[np.argmax(counts > 1)]
            raise CalibrationError(f"duplicate calibration points: {what} point {k} occurs more than once")


def _flatness(sxx: np.ndarray, syy: np.ndarray, sxy: np.ndarray) -> np.ndarray:
    """Ratio of the smaller to the larger singular value of centred point sets.

    The arguments are the centred second moments of each set (sums of ``dx^2``,
    ``dy^2``, ``dx dy``). 0 means the set lies on a line, 1 that it is spread
    equally in all directions; translating, rotating or scaling a set keeps it.
    """
    half_trace = (sxx + syy) / 2.0
    root = np.sqrt(((sxx - syy) / 2.0) ** 2 + sxy ** 2)
    big = half_trace + root
    small = np.maximum(half_trace - root, 0.0)
    return np.sqrt(small / np.maximum(big, np.finfo(float).tiny))


def _check_general_position(points: np.ndarray, what: str) -> None:
    """Raise unless some 4 of the (normalised) points have no 3 on a line.

    A planar set has no such 4 points exactly when all of it, or all of it but one
    point, lies on one line; both are tested with the flatness ratio, the second
    for every point left out in turn.
    """
    n = len(points)
    c = points - points.mean(axis=0)
    x, y = c[:, 0], c[:, 1]
    sxx, syy, sxy = (x * x).sum(), (y * y).sum(), (x * y).sum()
    ratio = float(_flatness(np.array(sxx), np.array(syy), np.array(sxy)))
    if ratio < COLLINEAR_TOLERANCE:
        raise CalibrationError(
            f"calibration points are collinear: the {n} {what} points lie on one line "
            f"(spread across the line is {ratio:.1e} of the spread along it); "
            "use at least 4 points, no 3 of them on a line")
    # moments of the set without point i, about its own centroid (which is -c_i / (n - 1))
    k = n / (n - 1)
    ratios = _flatness(sxx - k * x * x, syy - k * y * y, sxy - k * x * y)
    i = int(np.argmin(ratios))
    if ratios[i] < COLLINEAR_TOLERANCE:
        raise CalibrationError(
            f"calibration points are degenerate: all {what} points but point {i} lie on one line, "
            "so fewer than 4 are in general position; use at least 4 points, no 3 of them on a line")


def fit_homography(src: Any, dst: Any, *, labels: tuple[str, str] = ("source", "destination")) -> np.ndarray:
    """The 3x3 homography ``H`` with ``[dst, 1] ~ H [src, 1]``, by the normalised DLT.

    ``src`` and ``dst`` are (N, 2) arrays of corresponding points, N >= 4, at least
    4 of them in general position (no 3 on a line). Each set is translated to its
    centroid and scaled to mean distance sqrt(2); the 2N x 9 system ``A h = 0`` is
    solved by SVD (``h`` = last right singular vector); the result is denormalised
    and scaled so ``H[2, 2] = 1`` (unit Frobenius norm if ``H[2, 2]`` is ~0).
    ``labels`` name the two sets in error messages.

    Raises :class:`CalibrationError` for bad shapes, too few pairs, non-finite
    values, duplicate or collinear points, and pairs that determine no unique,
    non-singular homography.
    """
    src_name, dst_name = labels
    a = _as_points(src, f"{src_name} points")
    b = _as_points(dst, f"{dst_name} points")
    if len(a) != len(b):
        raise CalibrationError(f"{len(a)} {src_name} points but {len(b)} {dst_name} points; they must pair up")
    n = len(a)
    if n < 4:
        raise CalibrationError(f"need at least 4 point pairs, got {n}")
    for pts, name in ((a, src_name), (b, dst_name)):
        bad = ~np.isfinite(pts).all(axis=1)
        if bad.any():
            raise CalibrationError(f"{name} point {int(np.argmax(bad))} is not finite (NaN or infinity)")

    for pts, name in ((a, src_name), (b, dst_name)):
        spread = np.abs(pts - pts.mean(axis=0)).max()
        if not spread > 1e-12 * max(1.0, float(np.abs(pts).max())):
            raise CalibrationError(f"duplicate calibration points: all {n} {name} points coincide")
    ta, tb = _normaliser(a), _normaliser(b)
    na, nb = _apply(ta, a), _apply(tb, b)
    for pts, name in ((na, src_name), (nb, dst_name)):
        _check_duplicates(pts, name)
        _check_general_position(pts, name)

    x, y = na[:, 0], na[:, 1]
    u, v = nb[:, 0], nb[:, 1]
    zero, one = np.zeros(n), np.ones(n)
    rows_u = np.stack([x, y, one, zero, zero, zero, -u * x, -u * y, -u], axis=1)
    rows_v = np.stack([zero, zero, zero, x, y, one, -v * x, -v * y, -v], axis=1)
    system = np.zeros((max(2 * n, 9), 9))  # 4 pairs give 8 rows: a zero row keeps V square
    system[0:2 * n:2], system[1:2 * n:2] = rows_u, rows_v
    _, singular, vt = np.linalg.svd(system, full_matrices=False)
    if singular[-2] < UNIQUENESS_TOLERANCE * singular[0]:
        raise CalibrationError(
            "calibration points do not determine a unique homography: "
            "fewer than 4 of them are in general position")
    hn = vt[-1].reshape(3, 3)
    cond = np.linalg.cond(hn)
    if not np.isfinite(cond) or cond > MAX_CONDITION:
        raise CalibrationError(
            f"calibration is degenerate: the fitted homography is nearly singular (condition number {cond:.1e}); "
            "are 3 of the points on a line in one set but not in the other?")
    w = na @ hn[2, :2] + hn[2, 2]
    if not ((w > 0).all() or (w < 0).all()):
        raise CalibrationError(
            "calibration points are inconsistent: no view of a plane maps them onto each other "
            "(are two point pairs swapped?)")

    h = np.linalg.inv(tb) @ hn @ ta
    return _scaled(h)


def _scaled(h: np.ndarray) -> np.ndarray:
    """``h`` scaled so ``h[2, 2] = 1``, or to unit Frobenius norm if ``h[2, 2]`` is ~0."""
    norm = np.linalg.norm(h)
    if abs(h[2, 2]) > 1e-12 * norm:
        return h / h[2, 2]
    return h / norm


def map_points(h: np.ndarray, points: Any) -> np.ndarray:
    """Apply the 3x3 projective matrix ``h`` to (2,) or (N, 2) points; same shape out."""
    p = np.asarray(points, dtype=float)
    if p.shape == (2,):
        return _apply(h, p[None])[0]
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"points must be (2,) or (N, 2), got shape {p.shape}")
    return _apply(h, p)


# --------------------------------------------------------------------------- calibration

MAX_PIXEL = 1e5  # image coordinates beyond this are no camera's
MAX_TABLE_M = 20.0  # table coordinates are metres; beyond this they are not
MAX_RESIDUAL_MM = 20.0  # a pair this far (mm) off the fitted homography ...
RESIDUAL_SPREAD = 10.0  # ... and this many times the median residual is a mistaken pair


@dataclass(frozen=True, eq=False)
class Calibration:
    """Corresponding image and table points, and the homographies they determine.

    ``image_points`` (N, 2) are pixels ``(u, v)``; ``table_points`` (N, 2) are the
    same points on the table, ``(x, y)`` in metres. ``intrinsics`` (optional) are
    needed for :meth:`camera_pose` and :func:`vsl.camera.pose.height_map`.
    ``workspace`` (optional, ``(xmin, ymin, xmax, ymax)`` in metres) is the part of the
    table the robot watches; without it, the rectangle the table points span.
    ``homography`` (image -> table) and ``inverse`` (table -> image) are computed on
    construction. Instances compare by identity; compare :meth:`to_dict` outputs for
    equality of content.
    """

    image_points: np.ndarray
    table_points: np.ndarray
    intrinsics: Intrinsics | None = None
    workspace: tuple[float, float, float, float] | None = None
    homography: np.ndarray = field(init=False, repr=False)
    inverse: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.intrinsics is not None and not isinstance(self.intrinsics, Intrinsics):
            raise CalibrationError(f"intrinsics must be an Intrinsics, got {type(self.intrinsics).__name__}")
        if self.workspace is not None:
            object.__setattr__(self, "workspace", workspace_from(self.workspace, "workspace"))
        image = _as_points(self.image_points, "image points")
        table = _as_points(self.table_points, "table points")
        if image.size and np.isfinite(image).all() and np.abs(image).max() > MAX_PIXEL:
            raise CalibrationError(f"image points reach {np.abs(image).max():.3g} pixels; no camera image is that large")
        if table.size and np.isfinite(table).all() and np.abs(table).max() > MAX_TABLE_M:
            raise CalibrationError(f"table points reach {np.abs(table).max():.3g}; they are in metres and a table "
                                   f"is at most {MAX_TABLE_M:.0f} m across (millimetres given?)")
        h = fit_homography(image, table, labels=("image", "table"))
        inv = _scaled(np.linalg.inv(h))
        for name, arr in (("image_points", image), ("table_points", table), ("homography", h), ("inverse", inv)):
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        res = self.residuals_mm()
        worst = int(np.argmax(res))
        if len(res) > 4 and res[worst] > max(MAX_RESIDUAL_MM, RESIDUAL_SPREAD * float(np.median(res))):
            raise CalibrationError(
                f"point pair {worst} (image {image[worst].round(1).tolist()}, table {table[worst].tolist()}) is "
                f"{res[worst]:.0f} mm off the homography that the others give (median {float(np.median(res)):.1f} mm):"
                " a swapped or mistyped pair?")

    def image_to_table(self, points: Any) -> np.ndarray:
        """Table (x, y) of image pixels (u, v); (2,) or (N, 2) in, same shape out."""
        return map_points(self.homography, points)

    def table_to_image(self, points: Any) -> np.ndarray:
        """Image pixels (u, v) of table points (x, y); (2,) or (N, 2) in, same shape out."""
        return map_points(self.inverse, points)

    def area(self) -> tuple[np.ndarray, np.ndarray]:
        """The lower and upper table corners (x, y) of the part of the table the robot watches:
        the workspace, or the rectangle the table points span."""
        if self.workspace is not None:
            x0, y0, x1, y1 = self.workspace
            return np.array([x0, y0]), np.array([x1, y1])
        return self.table_points.min(0), self.table_points.max(0)

    def residuals_mm(self) -> np.ndarray:
        """Per pair, the distance (mm) between the mapped image point and its table point."""
        return 1000.0 * np.linalg.norm(self.image_to_table(self.image_points) - self.table_points, axis=1)

    def camera_pose(self) -> CameraPose:
        """The camera pose, by :func:`vsl.camera.pose.pose_from_homography`; needs ``intrinsics``."""
        if self.intrinsics is None:
            raise CalibrationError("intrinsics are needed to recover the camera pose; this calibration has none")
        return pose_from_homography(self.inverse, self.intrinsics, self.table_points)

    def to_dict(self) -> dict:
        """JSON-ready: ``{"image_points": [[u, v], ...], "table_points": [[x, y], ...], "intrinsics": {...}}``."""
        d: dict = {"image_points": self.image_points.tolist(), "table_points": self.table_points.tolist()}
        if self.intrinsics is not None:
            d["intrinsics"] = self.intrinsics.to_dict()
        if self.workspace is not None:
            d["workspace"] = list(self.workspace)
        return d

    @classmethod
    def from_dict(cls, d: Any, source: str = "calibration") -> "Calibration":
        """Inverse of :meth:`to_dict`; errors name ``source`` and the offending key."""
        if not isinstance(d, dict):
            raise CalibrationError(f"{source}: expected a mapping, got {type(d).__name__}")
        allowed = {"image_points", "table_points", "intrinsics", "workspace"}
        unknown = sorted(set(d) - allowed)
        if unknown:
            raise CalibrationError(f"{source}.{unknown[0]}: unknown key (expected {', '.join(sorted(allowed))})")
        image = pairs_from_dict(d, "image_points", "[u, v]", source)
        table = pairs_from_dict(d, "table_points", "[x, y]", source)
        if len(image) != len(table):
            raise CalibrationError(
                f"{source}: {len(image)} image_points but {len(table)} table_points; they must pair up")
        intrinsics = None
        if "intrinsics" in d:
            intrinsics = intrinsics_from_dict(d["intrinsics"], f"{source}.intrinsics")
        workspace = workspace_from(d["workspace"], f"{source}.workspace") if "workspace" in d else None
        try:
            return cls(image, table, intrinsics, workspace)
        except CalibrationError as e:
            raise CalibrationError(f"{source}: {e}") from None


def is_finite_number(value: Any) -> bool:
    """A real number (not a bool) that is neither NaN nor infinite, nor too large to be a float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an integer of hundreds of digits
        return False


def workspace_from(value: Any, where: str) -> tuple[float, float, float, float]:
    """``[xmin, ymin, xmax, ymax]`` in metres, a rectangle of a table; errors name ``where``."""
    if (not isinstance(value, (list, tuple)) or len(value) != 4 or not all(is_finite_number(v) for v in value)):
        raise CalibrationError(f"{where}: expected [xmin, ymin, xmax, ymax] in metres, got {value!r}")
    x0, y0, x1, y1 = (float(v) for v in value)
    if not (x0 < x1 and y0 < y1):
        raise CalibrationError(f"{where}: [{x0:g}, {y0:g}, {x1:g}, {y1:g}] is empty: xmin < xmax and ymin < ymax "
                               "are needed")
    if max(abs(x0), abs(y0), abs(x1), abs(y1)) > MAX_TABLE_M:
        raise CalibrationError(f"{where}: reaches {max(abs(x0), abs(y0), abs(x1), abs(y1)):.3g}; it is in metres and "
                               f"a table is at most {MAX_TABLE_M:.0f} m across (millimetres given?)")
    return x0, y0, x1, y1


def pairs_from_dict(d: dict, key: str, shape: str, source: str) -> np.ndarray:
    """``d[key]``, a list of (N) pairs of finite numbers, as an (N, 2) array; errors name ``source.key``."""
    if key not in d:
        raise CalibrationError(f"{source}.{key}: missing")
    value = d[key]
    if not isinstance(value, list) or not all(
            isinstance(p, list) and len(p) == 2 and all(is_finite_number(c) for c in p) for p in value):
        raise CalibrationError(f"{source}.{key}: expected a list of {shape} pairs of finite numbers")
    return np.array(value, dtype=float).reshape(-1, 2)


def intrinsics_from_dict(value: Any, where: str) -> Intrinsics:
    """Validated pinhole intrinsics from a mapping; errors name ``where`` and the key.

    Lens distortion is not a calibration's: a calibration is of undistorted images, and a
    demonstration's ``demo.json`` gives the distortion beside the intrinsics, which
    :func:`vsl.camera.lens.read_calibration` undoes when the folder is loaded."""
    if not isinstance(value, dict):
        raise CalibrationError(f"{where}: expected a mapping with fx, fy, cx, cy, width, height")
    if "distortion" in value:
        raise CalibrationError(f"{where}.distortion: this calibration is of undistorted images; lens distortion is "
                               "given in a demonstration's demo.json, whose loader undoes it")
    unknown = sorted(set(value) - {"fx", "fy", "cx", "cy", "width", "height"})
    if unknown:
        raise CalibrationError(f"{where}.{unknown[0]}: unknown key (expected fx, fy, cx, cy, width, height"
                               " and, in a demo.json, distortion)")
    for key in ("fx", "fy", "cx", "cy", "width", "height"):
        if key not in value:
            raise CalibrationError(f"{where}.{key}: missing")
        if not is_finite_number(value[key]):
            raise CalibrationError(f"{where}.{key}: expected a finite number, got {value[key]!r}")
    for key in ("width", "height"):
        if value[key] != int(value[key]) or value[key] <= 0:
            raise CalibrationError(f"{where}.{key}: expected a positive whole number, got {value[key]!r}")
    for key in ("fx", "fy"):
        if value[key] <= 0:
            raise CalibrationError(f"{where}.{key}: expected a positive focal length, got {value[key]!r}")
    return Intrinsics.from_dict(value)
