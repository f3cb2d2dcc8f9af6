"""The world seen from above: a camera frame rectified onto the table, with heights and features.

A :class:`TopView` is what learning and matching work on. It holds the rectified RGB image on a
:class:`~vsl.camera.rectification.Canvas`, the height above the table of what is seen at each
canvas pixel (when the camera gives depth), and the image's local features with their *true*
table positions: a feature seen on the top of a 5 cm stack is moved from where its ray meets the
table to where it really is (:func:`~vsl.camera.pose.correct_parallax`). Every position that leaves
this module is in table metres, so nothing downstream depends on where the camera stood.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import cv2
import numpy as np

from vsl.camera.calibration import Calibration
from vsl.camera.pose import CameraPose, height_map
from vsl.camera.rectification import Canvas, rectify
from vsl.errors import VslError
from vsl.perception.features import FeatureExtractor, Features, SiftExtractor
from vsl.records import SnapshotLike

DEFAULT_RESOLUTION = 0.001  # metres per canvas pixel
HEIGHT_STEP = 0.002  # the vertical line at a point is searched for its surface this finely (m)


@dataclass(frozen=True, eq=False)
class WindowMap:
    """How a view is seen from straight above in a window (:meth:`TopView.window_map`): its
    pixels where nothing is seen and those of raised surfaces (flat indices), and where the
    view sees each of those (canvas col, row)."""

    hidden: np.ndarray  # flat indices
    raised: np.ndarray  # flat indices
    seen: np.ndarray  # (len(raised), 2) float32


def table_canvas(calibration: Calibration, resolution: float = DEFAULT_RESOLUTION, margin: float = 0.0,
                 max_height: float = 0.0) -> Canvas:
    """The canvas spanning the calibration's area (the area the robot knows), plus ``margin``.

    A surface at height ``h`` is seen where its ray meets the table, farther from the nadir
    by ``H / (H - h)`` (``H`` the camera's height). With ``max_height`` and the camera's
    intrinsics the canvas also holds where anything up to that high standing in the area is
    seen, as far as the camera image reaches, so that the top of a tall tower near the edge
    is not cut off.
    """
    lo, hi = calibration.area()
    lo, hi = lo - margin, hi + margin
    if max_height > 0 and calibration.intrinsics is not None:
        pose = calibration.camera_pose()
        k = pose.height / (pose.height - min(max_height, 0.5 * pose.height))
        seen_lo, seen_hi = pose.nadir + (lo - pose.nadir) * k, pose.nadir + (hi - pose.nadir) * k
        im = calibration.intrinsics
        corners = np.array([[0, 0], [im.width, 0], [im.width, im.height], [0, im.height]], float) - 0.5
        w = (calibration.homography @ np.column_stack([corners, np.ones(4)]).T)[2]
        if np.all(w * w[0] > 0):  # the whole image looks down at the table: clip to what it shows
            shown = calibration.image_to_table(corners)
            seen_lo, seen_hi = np.maximum(seen_lo, shown.min(0)), np.minimum(seen_hi, shown.max(0))
        lo, hi = np.minimum(lo, seen_lo), np.maximum(hi, seen_hi)
        lo, hi = np.floor(lo / resolution) * resolution, np.ceil(hi / resolution) * resolution
    return Canvas(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]), resolution)


@dataclass(frozen=True, eq=False)
class TopView:
    """One camera frame rectified onto ``canvas``; see the module docstring."""

    rgb: np.ndarray
    height: np.ndarray | None
    canvas: Canvas
    camera: CameraPose | None
    glance: np.ndarray | None = field(default=None, repr=False)  # the camera frame made small (vsl.camera.cutting.glance)
    _cache: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_snapshot(cls, snapshot: SnapshotLike, calibration: Calibration, canvas: Canvas) -> "TopView":
        rgb = rectify(snapshot.rgb, calibration, canvas)
        height = camera = None
        if snapshot.depth is not None and calibration.intrinsics is not None:
            height = rectify(height_map(snapshot.depth, calibration), calibration, canvas,
                             interpolation=cv2.INTER_NEAREST, border_value=np.nan)
            camera = calibration.camera_pose()
        elif calibration.intrinsics is not None:
            camera = calibration.camera_pose()
        return cls(rgb, height, canvas, camera)

    # -- coordinates ----------------------------------------------------------------
    def to_pixels(self, xy: np.ndarray) -> np.ndarray:
        return self.canvas.table_to_canvas(xy)

    def to_table(self, pixels: np.ndarray) -> np.ndarray:
        return self.canvas.canvas_to_table(pixels)

    def heights_at_pixels(self, pixels: np.ndarray, radius: int = 1) -> np.ndarray:
        """Median height around canvas pixels (N, 2); 0 where unknown or without depth."""
        pixels = np.atleast_2d(pixels)
        if self.height is None:
            return np.zeros(len(pixels))
        h, w = self.height.shape
        cols = np.clip(np.round(pixels[:, 0]).astype(int), radius, w - 1 - radius)
        rows = np.clip(np.round(pixels[:, 1]).astype(int), radius, h - 1 - radius)
        offs = np.arange(-radius, radius + 1)
        stack = self.height[rows[:, None, None] + offs[None, :, None], cols[:, None, None] + offs[None, None, :]]
        stack = stack.reshape(len(pixels), -1)
        if not np.isfinite(stack).any():
            return np.zeros(len(pixels))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN rows give NaN, then 0
            out = np.nanmedian(stack, axis=1)
        return np.nan_to_num(out, nan=0.0)

    def true_xy(self, plane_xy: np.ndarray, heights: np.ndarray) -> np.ndarray:
        """Where points seen at ``plane_xy`` really are, given their heights."""
        if self.camera is None:
            return np.asarray(plane_xy, float)
        return _parallax(np.asarray(plane_xy, float), np.asarray(heights, float), self.camera)

    def plane_xy(self, true_xy: np.ndarray, heights: np.ndarray) -> np.ndarray:
        """Where points at ``true_xy`` and ``heights`` are seen on the table plane (inverse of :meth:`true_xy`)."""
        if self.camera is None:
            return np.asarray(true_xy, float)
        n, hc = self.camera.nadir, self.camera.height
        h = np.asarray(heights, float)
        if np.ndim(true_xy) == 2 and h.ndim == 1:
            h = h[:, None]
        return n + (np.asarray(true_xy, float) - n) * hc / (hc - h)

    def plane_map(self, height: float) -> np.ndarray:
        """3x3 map true table (x, y) at ``height`` -> where the view sees it on the table plane (the
        plane's homography, a scaling about the nadir: :meth:`plane_xy`); the identity without a
        camera pose or at the table."""
        if self.camera is None or height == 0.0:
            return np.eye(3)
        n, hc = self.camera.nadir, self.camera.height
        k = hc / (hc - min(height, 0.9 * hc))
        return np.array([[k, 0, n[0] * (1 - k)], [0, k, n[1] * (1 - k)], [0, 0, 1.0]])

    def heights_at(self, true_xy: np.ndarray, iterations: int = 3) -> np.ndarray:
        """Heights of the surface at true table positions (N, 2) (zeros without depth).

        The surface at true (x, y) is the highest height h at which the view sees a surface
        of height h where (x, y, h) is seen: the vertical line is sampled every
        :data:`HEIGHT_STEP` up to the highest thing in view, and a few fixed-point steps
        from the highest consistent sample settle on the surface. Starting from the table
        instead, the steps climb a tall tower's side a little at a time and stop short of
        its top. A point that no sample sees (hidden behind something tall) is settled from
        the table up.
        """
        pts = np.atleast_2d(np.asarray(true_xy, float))
        h = np.zeros(len(pts))
        if self.height is None:
            return h
        if self.camera is not None and len(pts) and self.top_height > HEIGHT_STEP:
            levels = np.arange(0.0, self.top_height + HEIGHT_STEP, HEIGHT_STEP)
            seen_at = self.plane_xy(np.repeat(pts, len(levels), axis=0), np.tile(levels, len(pts)))
            seen = self.heights_at_pixels(self.to_pixels(seen_at), radius=0).reshape(len(pts), len(levels))
            ok = np.abs(seen - levels[None, :]) <= HEIGHT_STEP
            highest = len(levels) - 1 - np.argmax(ok[:, ::-1], axis=1)
            h = np.where(ok.any(axis=1), seen[np.arange(len(pts)), highest], 0.0)
        for _ in range(iterations):
            h = self.heights_at_pixels(self.to_pixels(self.plane_xy(pts, h)), radius=2)
        return h

    @property
    def top_height(self) -> float:
        """The height of the highest thing in view (0 without depth), below the camera."""
        if "top" not in self._cache:
            top = 0.0
            if self.height is not None and np.isfinite(self.height).any():
                top = float(np.nanmax(self.height))
            if self.camera is not None:
                top = min(top, 0.9 * self.camera.height)
            self._cache["top"] = max(top, 0.0)
        return self._cache["top"]

    def height_at(self, true_xy: np.ndarray, iterations: int = 3) -> float:
        """Height of the surface at one true table position (0 without depth)."""
        return float(self.heights_at(np.asarray(true_xy, float)[None, :], iterations)[0])

    # -- appearance -------------------------------------------------------------------
    @property
    def gray(self) -> np.ndarray:
        if "gray" not in self._cache:
            self._cache["gray"] = cv2.cvtColor(self.rgb, cv2.COLOR_RGB2GRAY)
        return self._cache["gray"]

    @property
    def valid(self) -> np.ndarray:
        """Canvas pixels that the camera actually saw."""
        if "valid" not in self._cache:
            rgb = self.rgb  # (rgb.any(axis=2), 10 times faster)
            three = rgb.dtype == np.uint8 and rgb.ndim == 3 and rgb.shape[2] == 3
            self._cache["valid"] = (rgb[..., 0] | rgb[..., 1] | rgb[..., 2]) != 0 if three else rgb.any(axis=2)
        return self._cache["valid"]

    # -- the view from straight above ---------------------------------------------------
    @property
    def ortho_height(self) -> np.ndarray | None:
        """The height of the surface truly at each canvas pixel (a true orthographic height map).

        Canvas pixel p shows what its ray meets, at height h and truly at :meth:`true_xy`.
        Each pixel is moved there, and where several land on one pixel the highest is kept;
        where a pixel's surface was seen elsewhere and nothing lands, the table is hidden
        (behind something tall): NaN. None without depth.
        """
        if "ortho" not in self._cache:
            self._cache["ortho"] = None if self.height is None or self.camera is None else self._ortho()
        return self._cache["ortho"]

    @property
    def pose(self) -> CameraPose:
        """The camera's pose, which a view with depth or a camera-pose calibration has."""
        if self.camera is None:
            raise VslError("this view has no camera pose (a calibration without the camera's intrinsics)")
        return self.camera

    def _ortho(self) -> np.ndarray:
        h = self.height
        assert h is not None  # (only called with depth)
        out = h.astype(np.float32, copy=True)
        with np.errstate(invalid="ignore"):
            rows, cols = np.nonzero(h >= self._still)
        heights = h[rows, cols].astype(float)
        plane = self.to_table(np.stack([cols, rows], axis=1).astype(float)) if len(rows) else np.zeros((0, 2))
        move = np.linalg.norm(plane - self.pose.nadir, axis=1) * heights / self.pose.height >= \
            0.5 * self.canvas.resolution
        if not move.any():
            return out
        out[rows[move], cols[move]] = np.nan  # seen elsewhere: the table under it is hidden
        dest = np.round(self.to_pixels(self.true_xy(plane[move], heights[move]))).astype(np.int64)
        inside = (dest[:, 0] >= 0) & (dest[:, 0] < h.shape[1]) & (dest[:, 1] >= 0) & (dest[:, 1] < h.shape[0])
        order = np.argsort(-heights[move][inside], kind="stable")  # the highest first
        target = (dest[inside, 1] * h.shape[1] + dest[inside, 0])[order]
        first, at = np.unique(target, return_index=True)
        out.reshape(-1)[first] = heights[move][inside][order][at]
        return out

    def window_map(self, m: np.ndarray, size: tuple[int, int]) -> "WindowMap | None":
        """Where the view sees what is truly at each pixel of the window of ``size`` (cols, rows)
        whose pixel (col, row) lies at canvas pixel ``m @ (col, row, 1)``: the surface there, at
        height h, is where the plane z = h puts it, ``n + (q - n) H / (H - h)`` (``n`` the nadir,
        ``H`` the camera's height), a scaling about the nadir. Only pixels of surfaces high
        enough to be seen half a pixel away need it; None without depth."""
        if self.ortho_height is None:
            return None
        level = cv2.warpPerspective(self.ortho_height, m, size, flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP,
                                    borderMode=cv2.BORDER_CONSTANT, borderValue=(np.nan,) * 4).ravel()
        with np.errstate(invalid="ignore"):
            raised = np.flatnonzero(level >= self._still)
        rows, cols = np.divmod(raised, size[0])
        q = m @ np.stack([cols, rows, np.ones(len(raised))]).astype(float)
        # the scaling about the nadir is one about the nadir's pixel on the canvas too
        nadir = self.to_pixels(self.pose.nadir)
        k = self.pose.height / (self.pose.height - np.minimum(level[raised], 0.9 * self.pose.height))
        seen = nadir + ((q[:2] / q[2]).T - nadir) * k[:, None]
        return WindowMap(np.flatnonzero(~np.isfinite(level)), raised, seen.astype(np.float32))

    @property
    def _still(self) -> float:
        """Surfaces lower than this are seen less than half a pixel from where they are, anywhere."""
        c = self.canvas
        corners = np.array([[c.xmin, c.ymin], [c.xmax, c.ymax], [c.xmin, c.ymax], [c.xmax, c.ymin]])
        reach = float(np.linalg.norm(corners - self.pose.nadir, axis=1).max())
        return 0.5 * c.resolution * self.pose.height / reach

    def sample(self, image: np.ndarray, m: np.ndarray, size: tuple[int, int], fill: float = 0,
               where: "WindowMap | None" = None) -> np.ndarray:
        """A canvas image (the view's own, or a mask or map on its canvas) in that window, through
        ``m`` and, with ``where`` (a :meth:`window_map`), each raised surface from where it is
        seen. Colour and grey images are sampled bilinearly, others at the nearest pixel;
        ``fill`` where nothing is seen."""
        kind = image.dtype
        src = image.astype(np.uint8) if kind == np.bool_ else image
        flags = cv2.INTER_LINEAR if kind == np.uint8 else cv2.INTER_NEAREST
        border = (float(fill),) * 4
        out = cv2.warpPerspective(src, m, size, flags=flags | cv2.WARP_INVERSE_MAP, borderValue=border)
        if where is not None:
            flat = out.reshape(size[0] * size[1], -1)
            if len(where.raised):
                width = 1024  # remap takes maps of at most 32767 columns
                rows = -(-len(where.raised) // width)
                flat_grid = np.full((rows * width, 2), -1.0, np.float32)
                flat_grid[:len(where.raised)] = where.seen
                grid = flat_grid.reshape(rows, width, 2)
                vals = cv2.remap(src, grid[..., 0], grid[..., 1], flags, borderMode=cv2.BORDER_CONSTANT,
                                 borderValue=border)
                flat[where.raised] = vals.reshape(rows * width, -1)[:len(where.raised)]
            flat[where.hidden] = fill
        return out.astype(bool) if kind == np.bool_ else out

    def ortho(self, what: str) -> np.ndarray:
        """The whole view seen straight from above (:meth:`window_map`): its ``"rgb"``, ``"gray"``
        or ``"valid"`` image; the view's own without depth."""
        key = ("ortho", what)
        if key not in self._cache:
            size = (self.canvas.width, self.canvas.height)
            image = {"rgb": self.rgb, "gray": self.gray, "valid": self.valid}[what]
            self._cache[key] = self.sample(image, np.eye(3), size, 0, self.window_map(np.eye(3), size))
        return self._cache[key]

    def in_plane(self, what: str, height: float) -> np.ndarray:
        """The whole view as the plane z = ``height`` shows it where it truly is (its ``"gray"`` or
        ``"valid"`` image): each canvas pixel from where the view sees that plane's point
        (:meth:`plane_map`); for a view without depth, whose things are all seen on the table plane."""
        key = ("plane", what, round(float(height), 6))
        if key not in self._cache:
            a = self.canvas.affine()
            image = {"gray": self.gray, "valid": self.valid}[what]
            self._cache[key] = self.sample(image, a @ self.plane_map(height) @ np.linalg.inv(a),
                                           (self.canvas.width, self.canvas.height), 0)
        return self._cache[key]

    def features(self, extractor: FeatureExtractor | None = None) -> Features:
        """Local features of the whole view (computed once per view and extractor)."""
        extractor = extractor or SiftExtractor()
        key = ("features", extractor.name)
        if key not in self._cache:
            self._cache[key] = extractor.extract(self)
        return self._cache[key]

    def with_features(self, features: Features, extractor: FeatureExtractor | None = None) -> "TopView":
        """The same frame whose :meth:`features` are ``features`` (a part of its own, to match there alone)."""
        key = ("features", (extractor or SiftExtractor()).name)
        return TopView(self.rgb, self.height, self.canvas, self.camera, self.glance, {**self._cache, key: features})

    def features_in_pixels(self, c0: int, r0: int, c1: int, r1: int, margin: int = 24,
                           extractor: FeatureExtractor | None = None) -> Features:
        """Features of the canvas rectangle [c0, c1) x [r0, r1): the whole view's if known, else
        computed on the rectangle plus ``margin`` alone (learning pays for the regions it looks at)."""
        extractor = extractor or SiftExtractor()
        h, w = self.gray.shape
        c0, r0, c1, r1 = max(0, c0), max(0, r0), min(w, c1), min(h, r1)
        if ("features", extractor.name) in self._cache:
            f = self._cache[("features", extractor.name)]
        else:  # a rectangle asked for again (learning looks at an object's twice) is not computed again
            crop = (max(0, c0 - margin), max(0, r0 - margin), min(w, c1 + margin), min(h, r1 + margin))
            if ("crop", extractor.name, crop) not in self._cache:
                self._cache[("crop", extractor.name, crop)] = extractor.extract(self, offset=crop[:2], crop=crop)
            f = self._cache[("crop", extractor.name, crop)]
        if len(f) == 0:
            return f
        pix = self.to_pixels(self.plane_xy(f.xy, f.height))
        keep = (pix[:, 0] >= c0) & (pix[:, 0] < c1) & (pix[:, 1] >= r0) & (pix[:, 1] < r1)
        return f.subset(keep)


def _parallax(p: np.ndarray, h: np.ndarray, camera: CameraPose) -> np.ndarray:
    n, hc = camera.nadir, camera.height
    h = np.minimum(h, 0.9 * hc)
    if p.ndim == 2 and h.ndim == 1:
        h = h[:, None]
    return n + (p - n) * (hc - h) / hc


def require_same_canvas(a: TopView, b: TopView) -> None:
    if a.canvas != b.canvas or a.rgb.shape != b.rgb.shape:
        raise VslError("the two views are on different canvases")
