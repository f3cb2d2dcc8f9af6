"""The scene's camera images, rendered for less and pixel for pixel the same.

PyBullet's software renderer spends most of a frame on the table: triangles whose bounding
boxes cover the whole image. What does not move (the table and the fiducials; the landmarks
where they lie) is rendered once as the *static layer* and kept, with its depth; each frame
then renders only what moves (objects, the arm) over an empty background, the *moving
layer*, and takes per pixel whichever layer is nearer. That is exact because the renderer
draws every triangle on its own against its depth buffer (no shadows, no blending, no
transparency), so each pixel shows the nearest fragment of all bodies, which is the nearer
of the two layers' nearest fragments. Where the two layers' depth values come within
rounding of each other (:data:`TIE_ULPS`) and their colours differ, which fragment won is
not known here, and that frame is rendered whole (in the Hanoi task about one frame in
eight, for a pixel or two). A body is left out of a layer by giving it zero alpha, which
the renderer skips, and is put back exactly as it was; a moving body that provably projects
off the image (the arm at rest) is left out of the moving layer too. And a frame of a world
in which nothing has moved since the last one is that frame again, not a new render.

The static layers are kept by what they show (the camera, and each static body's mesh,
texture and pose), so worlds whose tables look the same share them: the table's and the
fiducials' layer is rendered once per process and camera. Pure sensing: nothing here moves a
body or steps the physics.
"""

from __future__ import annotations

import hashlib
from collections import OrderedDict
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np
import pybullet as p

from sim.camera import CameraSpec, camera_buffers, camera_image, metric_depth
from vsl.records import Snapshot

#: Static layers kept in this process, by what they show (each about 18 MB at 1280x960).
STATIC_LAYERS_KEPT = 4
_static_layers: OrderedDict = OrderedDict()


def file_digest(paths: Iterable[Path]) -> str:
    """What a body looks like, as a digest of the files its visual shape is made of."""
    h = hashlib.sha1()
    for path in paths:
        h.update(path.name.encode())
        h.update(path.read_bytes() if path.exists() else b"-")
    return h.hexdigest()


def _pose_of(client: int, body: int) -> tuple:
    pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
    return tuple(pos) + tuple(orn)


def _joints_of(client: int, body: int) -> tuple:
    n = p.getNumJoints(body, physicsClientId=client)
    if n == 0:
        return ()
    return tuple(s[0] for s in p.getJointStates(body, list(range(n)), physicsClientId=client))


class _Hidden:
    """Zero alpha on every visual shape of ``bodies`` while inside; their own colours back after."""

    def __init__(self, client: int, bodies: Iterable[int]):
        self.client = client
        self.shapes = []
        for body in bodies:
            seen: dict[int, int] = {}
            for shape in p.getVisualShapeData(body, physicsClientId=client):
                link = shape[1]
                index = seen.get(link, 0)
                seen[link] = index + 1
                self.shapes.append((body, link, index, list(shape[7])))

    def _paint(self, keep_alpha: bool) -> None:
        for body, link, index, rgba in self.shapes:
            colour = rgba if keep_alpha else rgba[:3] + [0.0]
            p.changeVisualShape(body, link, shapeIndex=index, rgbaColor=colour, physicsClientId=self.client)

    def __enter__(self) -> "_Hidden":
        self._paint(False)
        return self

    def __exit__(self, *exc) -> None:
        self._paint(True)


class LayeredCamera:
    """Renders ``spec``'s images of PyBullet ``client``; ``static`` gives, for each body that
    only the tutor ever moves (in the order they were created), its id and a digest of how it
    looks, the first ``fixed`` of them never moved at all (the table, the fiducials: their layer
    is kept apart, so that a world whose landmarks lie elsewhere renders only its landmarks
    anew). Every other body of the client is moving."""

    def __init__(self, client: int, static: Sequence[tuple[int, str]], fixed: int = 0):
        self.client = client
        self.static = list(static)
        self.fixed = fixed
        self._last: tuple | None = None  # (state, snapshot) of the last frame

    def _moving(self) -> list[int]:
        static = {body for body, _ in self.static}
        ids = (p.getBodyUniqueId(i, physicsClientId=self.client) for i in range(p.getNumBodies(physicsClientId=self.client)))
        return [b for b in ids if b not in static]

    def _static_key(self, spec: CameraSpec, bodies: Sequence[tuple[int, str]] | None = None) -> tuple:
        return (spec,) + tuple((digest, _pose_of(self.client, body)) for body, digest in
                               (self.static if bodies is None else bodies))

    def _state(self, spec: CameraSpec, moving: list[int]) -> tuple:
        return (self._static_key(spec),) + tuple((b, _pose_of(self.client, b), _joints_of(self.client, b))
                                                for b in moving)

    def _layer(self, spec: CameraSpec, key: tuple, shown: Sequence[int]) -> tuple[np.ndarray, ...]:
        """The colours, depth buffer, depths in metres and bodies of the bodies ``shown`` alone
        (kept by ``key``)."""
        layer = _static_layers.get(key)
        if layer is None:
            rgba, z, seg = self._alone(spec, shown)
            layer = _keep(key, (rgba[:, :, :3].copy(), z, metric_depth(spec, z), seg))
        _static_layers.move_to_end(key)
        return layer

    def _all(self) -> list[int]:
        return [p.getBodyUniqueId(i, physicsClientId=self.client) for i in range(p.getNumBodies(physicsClientId=self.client))]

    def _alone(self, spec: CameraSpec, shown: Iterable[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The renderer's buffers (colour with alpha, depth, body per pixel) of the bodies ``shown`` alone."""
        shown = set(shown)
        with _Hidden(self.client, [b for b in self._all() if b not in shown]):
            return camera_buffers(spec, self.client, segmentation=True)

    def _static_layer(self, spec: CameraSpec, key: tuple, moving: list[int]) -> tuple[np.ndarray, ...]:
        """The static layer's colours, depth buffer, depths in metres and bodies: the fixed bodies'
        layer (kept) with the landmarks' composited over it, or, where those tie, rendered whole."""
        layer = _static_layers.get(key)
        if layer is not None:
            _static_layers.move_to_end(key)
            return layer
        ids = [body for body, _ in self.static]
        fixed, landmarks = ids[: self.fixed], ids[self.fixed:]
        if fixed and landmarks and max(fixed) < min(landmarks):
            rgb_f, z_f, depth_f, seg_f = self._layer(spec, self._static_key(spec, self.static[: self.fixed]), fixed)
            rgba_l, z_l, seg_l = self._alone(spec, landmarks)
            rgb_l = rgba_l[:, :, :3]
            if not len(_ambiguous(rgb_f, z_f, rgb_l, z_l)[0]):
                nearer = z_l < z_f
                rgb, z, depth, seg = rgb_f.copy(), z_f.copy(), depth_f.copy(), seg_f.copy()
                rgb[nearer], z[nearer], seg[nearer] = rgb_l[nearer], z_l[nearer], seg_l[nearer]
                depth[nearer] = metric_depth(spec, z_l[nearer])
                return _keep(key, (rgb, z, depth, seg))
        return self._layer(spec, key, ids)

    def render(self, spec: CameraSpec) -> Snapshot:
        moving = self._moving()
        state = self._state(spec, moving)
        if self._last is None or self._last[0] != state:
            self._last = (state, self._frame(spec, state[0], moving))
        return self._last[1]()  # a frame of its own: whoever gets it may write into it

    def _frame(self, spec: CameraSpec, static_key: tuple, moving: list[int]) -> Callable[[], Snapshot]:
        """Render the frame; what it returns makes (and makes again) its snapshot from what was rendered."""
        static = [body for body, _ in self.static]
        if moving and static and max(static) > min(moving):
            return self._whole(spec)
        rgb_s, z_s, depth_s, seg_s = self._static_layer(spec, static_key, moving)
        basis = _Basis(spec)
        unseen = set(b for b in moving if out_of_view(self.client, b, spec, basis))  # (the arm at rest)
        rgba_m, z_m, seg_m = self._alone(spec, [b for b in moving if b not in unseen])
        rgb_m = rgba_m[:, :, :3]
        ties = _ambiguous(rgb_s, z_s, rgb_m, z_m)
        if len(ties[0]):
            # Which of two fragments a hair apart won is the renderer's to say: render the bodies
            # that won either layer there, alone (unless the table or a fiducial is one of them,
            # and then the whole frame). Nothing else has a fragment as near at those pixels.
            owners = set(seg_s[ties].tolist()) | set(seg_m[ties].tolist())
            if owners & set(static[: self.fixed]) or min(owners) < 0:
                return self._whole(spec)
            rgba_t, z_t, _ = self._alone(spec, owners)
            tied_rgb, tied_depth = rgba_t[ties][:, :3], metric_depth(spec, z_t[ties])
        nearer = z_m < z_s
        rows, cols = np.flatnonzero(nearer.any(axis=1)), np.flatnonzero(nearer.any(axis=0))
        box = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1)) if len(rows) else None
        depth_m = None if box is None else metric_depth(spec, z_m[box])  # (pixel by pixel as of the whole)

        def composite() -> Snapshot:
            rgb, depth = rgb_s.copy(), depth_s.copy()
            if box is not None:
                np.copyto(rgb[box], rgb_m[box], where=nearer[box][:, :, None])
                np.copyto(depth[box], depth_m, where=nearer[box])
            if len(ties[0]):
                rgb[ties], depth[ties] = tied_rgb, tied_depth
            return Snapshot(rgb, depth, spec.intrinsics())
        return composite

    def _whole(self, spec: CameraSpec) -> Callable[[], Snapshot]:
        rgb, z = camera_image(spec, self.client)
        depth = metric_depth(spec, z)
        return lambda: Snapshot(rgb.copy(), depth.copy(), spec.intrinsics())


def _keep(key: tuple, layer: tuple) -> tuple:
    _static_layers[key] = layer
    while len(_static_layers) > STATIC_LAYERS_KEPT:
        _static_layers.popitem(last=False)
    return layer


#: Depth buffer values this close (in units in the last place of floats in [0.5, 1)) may hide
#: either order of the fragments behind them. PyBullet turns the renderer's depth ``d`` into
#: ``f (n + d) / (2 f n + f d - n d)`` in mixed float and double precision, which keeps the order
#: only up to rounding: over every float ``d`` from the near to the far plane the result runs
#: backwards by at most 3 such units.
TIE_ULPS = 4
_TIE = TIE_ULPS * float(np.spacing(np.float32(0.5)))


def _ambiguous(rgb_s: np.ndarray, z_s: np.ndarray, rgb_m: np.ndarray,
               z_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pixels (rows, columns) whose two layers' depth buffer values are too close to tell
    which fragment the renderer kept (see :data:`TIE_ULPS`: an object's edge on the table, say)
    and which differ in colour or depth, so that it matters."""
    close = np.abs(z_m - z_s) <= _TIE
    if not close.any():
        return np.empty(0, np.intp), np.empty(0, np.intp)
    ys, xs = np.nonzero(close)
    differ = np.any(rgb_m[ys, xs] != rgb_s[ys, xs], axis=1) | (z_m[ys, xs] != z_s[ys, xs])
    return ys[differ], xs[differ]


#: A body counts as out of view when each of its meshes' boxes projects this many pixels off the image.
OUT_OF_VIEW_MARGIN_PX = 8.0
_mesh_boxes: dict[str, np.ndarray | None] = {}


def _mesh_box(path: str) -> np.ndarray | None:
    """The 8 corners of the box around an OBJ file's vertices (None if it cannot be read)."""
    if path not in _mesh_boxes:
        try:
            with open(path, encoding="utf-8", errors="replace") as f:
                v = np.array([line.split()[1:4] for line in f if line.startswith("v ")], dtype=float)
        except (OSError, ValueError):
            v = np.empty((0, 3))
        if len(v) == 0:
            _mesh_boxes[path] = None
        else:
            lo, hi = v.min(0), v.max(0)
            _mesh_boxes[path] = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                                          for z in (lo[2], hi[2])])
    return _mesh_boxes[path]


class _Basis:
    """The camera's frame for projecting many points: eye, optical axis, image right and down."""

    def __init__(self, spec: CameraSpec):
        self.spec, self.eye, up = spec, spec.eye, spec.up
        self.fwd = np.asarray(spec.target, float) - self.eye
        self.fwd /= np.linalg.norm(self.fwd)
        self.right = np.cross(self.fwd, up)
        self.right /= np.linalg.norm(self.right)
        self.down = np.cross(self.fwd, self.right)
        self.k = spec.intrinsics()

    def depth_and_pixels(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rel = points - self.eye
        zc = rel @ self.fwd
        return zc, self.k.fx * (rel @ self.right) / zc + self.k.cx, self.k.fy * (rel @ self.down) / zc + self.k.cy


def out_of_view(client: int, body: int, spec: CameraSpec, basis: _Basis | None = None) -> bool:
    """Whether the camera provably sees nothing of ``body``: for every visual shape (each a mesh),
    the corners of the box around it lie in front of the camera and all beyond one edge of the
    image, by a margin. The mesh lies in the box and the projection keeps it inside the corners'
    hull, so every triangle of it falls off the image and the renderer draws no pixel of it."""
    shapes = p.getVisualShapeData(body, physicsClientId=client)
    if not shapes:
        return False
    basis = basis or _Basis(spec)
    m = OUT_OF_VIEW_MARGIN_PX
    for shape in shapes:
        link, geometry, scale, path = shape[1], shape[2], np.asarray(shape[3], float), shape[4]
        box = _mesh_box(path.decode() if isinstance(path, bytes) else str(path)) if geometry == p.GEOM_MESH else None
        if box is None:
            return False
        if link == -1:
            com_pos, com_orn = p.getBasePositionAndOrientation(body, physicsClientId=client)
            inertial = p.getDynamicsInfo(body, -1, physicsClientId=client)[3:5]
            frame = p.multiplyTransforms(com_pos, com_orn, *p.invertTransform(*inertial))
        else:
            state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=client)
            frame = (state[4], state[5])
        pos, orn = p.multiplyTransforms(*frame, shape[5], shape[6])
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        zc, u, v = basis.depth_and_pixels((box * scale) @ rot.T + np.asarray(pos))
        if np.any(zc <= spec.near * 1.5):
            return False
        if not (np.all(u < -m) or np.all(v < -m) or np.all(u > spec.width - 1 + m) or np.all(v > spec.height - 1 + m)):
            return False
    return True


def forget_static_layers() -> None:
    """Drop the static layers kept in this process (tests; memory)."""
    _static_layers.clear()
