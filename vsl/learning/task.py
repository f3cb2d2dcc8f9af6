"""Part I of Algorithm 4.7: learn each demonstrated operation from its two images alone.

For every operation the pre- and post-action images are rectified (:class:`TopView`),
subtracted (:func:`~vsl.perception.change.detect_changes`) and the changed regions split into
the pick region (the surface got lower, or the object's features left it) and the
place region. In each, the object's top face gives its pose: centre and long-axis
angle from the minimum-area rectangle of the face, height from depth, corrected for
parallax. The rotation between pick and place comes from matching the object's own
features (eqs. 4.1–4.5). The operation keeps a pre-pick observation (the object, in a
frame the size of the biggest object) and a pre-place observation (the place's
context before the object arrived, in a frame 2.5 times that), the observations
``O_pre`` and ``O_post`` that reproduction looks for in a new world.
"""

from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vsl.camera.calibration import Calibration
from vsl.camera.fiducials import FiducialLayout
from vsl.camera.lens import Lens
from vsl.camera.rectification import Canvas
from vsl.errors import CalibrationError, VslError
from vsl.geometry import wrap_angle
from vsl.learning.demonstration import Demonstration
from vsl.learning.regions import object_transform, split_regions
from vsl.learning.turns import object_turn
from vsl.learning.without_depth import heights_without_depth
from vsl.perception.change import Change, ChangeParams, Region, detect_changes
from vsl.perception.edges import EdgeParams
from vsl.perception.footprints import Footprint, dilate, face_footprint, features_in, features_mask, top_face
from vsl.perception.heights import HeightParams, at_height
from vsl.perception.homography import decompose
from vsl.perception.view import Features, TopView, table_canvas
from vsl.tolerances import DEFAULT, Tolerances

FRAME_MARGIN_PX = 8  # features are looked for this far around a frame, so that none on its edge is lost


log = logging.getLogger(__name__)

@dataclass(frozen=True)
class LearnParams:
    resolution: float = 0.001
    change: ChangeParams = field(default_factory=ChangeParams)
    place_frame_factor: float = 2.5  # pre-place frame = factor x biggest object (paper: 2-3)
    default_thickness: float = 0.02  # without depth nor the camera's intrinsics, nothing says how thick: a guess
    top_band: float = 0.005  # the top face: within this of the region's highest point (m)
    min_region_ratio: float = 0.25  # a third region this large relative to the second means two objects moved
    place_min_features: int = 20  # a place's smallest frame grows until it holds this many features
    top_percentile: float = 97.0  # a region's highest point, robust to stray pixels
    depth_change: float = 0.004  # regions whose heights changed by more than this in all tell pick from place (m)
    match_radius: float = 0.004  # the object's features agree between pick and place within this (m) ...
    match_angle_deg: float = 15.0  # ... and this in keypoint orientation
    outline_angle_deg: float = 3.0  # an outline not four-sided gives the place's axis only this close to the features'
    match_neighbours: int = 2  # each pick feature keeps this many nearest place features
    min_turn_inliers: int = 4  # so many agreeing features say how the object turned (and, without depth,
                               # which region it left; with fewer its pixels say it, by this margin:)
    look_margin: float = 0.15
    turn_min_look: float = 0.5  # ... and say how it turned where they reappear this alike (correlation)
    outline_fit_margin: float = 0.1  # the turns a top's outline allows fit it within this of the best (overlap) ...
    outline_min_fit: float = 0.75  # ... where the best fits this well (else the two are not the same face's)
    square_aspect: float = 1.15  # a footprint this close to square is symmetric by a quarter turn
    min_thickness: float = 0.005  # an object is at least this thick (m)
    object_margin: float = 1.15  # the object's frame is its longest side times this
    region_margin_px: int = 2  # a region's features are taken this many pixels beyond it
    mover_margin_px: int = 4  # objects moved later are left out of a place's context this far beyond them
    frame_growth: float = 1.25  # a place's frame grows by this factor until it holds enough features
    max_height: float = 0.25  # the views hold where anything up to this high above the table is seen (m)
    heights: HeightParams = field(default_factory=HeightParams)  # without depth (vsl.perception.heights)
    edges: EdgeParams = field(default_factory=EdgeParams)  # a flat thing's edges, without depth (vsl.perception.edges)


@dataclass(frozen=True, eq=False)
class Observation:
    """A learned observation: a frame of a demonstration view around an anchor point."""

    operation: int
    kind: str  # "pre" (pre-pick: the object) or "post" (pre-place: the place's context)
    view: TopView
    anchor: np.ndarray  # true (x, y) of the pick or place point
    height: float  # height of the observed surface at the anchor (object top, or the place's support)
    frame: float  # side of the captured frame (m)
    min_frame: float  # the smallest feasible frame (m), where matching starts
    core: Features  # features inside the smallest frame (the object, or the place's context)
    exclude: np.ndarray | None = None  # canvas pixels that do not belong to the observation
    world_plane: float | None = None  # without depth: its surface is looked for at this height in the world
    face: np.ndarray | None = None  # an object's top face (true x, y corners): without depth, what is compared


@dataclass(frozen=True, eq=False)
class LearnedOperation:
    """One demonstrated operation as learned from its pre and post images (Algorithm 4.7, Part I).

    ``pick`` and ``place`` are the object's footprints (table metres) where it was taken and where
    it was put, ``rotation`` the turn between them; ``pre_observation`` is the object as seen
    before the pick (its appearance, found again at reproduction) and ``post_observation`` the
    place's context (what the object was put relative to, found again to ground the place).
    ``change`` and the two regions are the image subtraction that found the operation.
    """

    index: int  # 1-based
    pick: Footprint
    place: Footprint
    rotation: float  # yaw change from pick to place (radians)
    thickness: float  # object height (m)
    pre_observation: Observation
    post_observation: Observation
    change: Change
    pick_region: Region
    place_region: Region
    object_matches: tuple[np.ndarray, np.ndarray]  # matched (pre, post) feature positions
    seconds: float
    thickness_sd: float | None = None  # how well the thickness is known (m; None: as well as depth says)
    thickness_from: str = "depth"  # what says how thick it is (a key of vsl.perception.heights.EVIDENCE)

    @property
    def name(self) -> str:
        return f"operation {self.index}"


@dataclass(frozen=True, eq=False)
class LearnedTask:
    """Everything learned from one demonstration: what the robot keeps to reproduce it.

    The ordered operations (each with its observations), the demonstration's top views on one
    table canvas, its calibration and the fiducial layout it came from (so that a new image can
    be calibrated again), and what looked wrong but did not stop learning. Direct replay
    (:class:`vsl.execution.replay.DirectReplay`) repeats it; :func:`symbolic.build_model` lifts it
    into a symbolic model. :meth:`save` and :meth:`load` keep it as a folder of JSON and images
    (no pickles). Nothing in it comes from a simulator: only images and a calibration.
    """

    operations: tuple[LearnedOperation, ...]
    biggest_object: float  # side of the biggest object's bounding square (m)
    views: tuple[TopView, ...]  # the demonstration views, first pre then each post
    seconds: float
    calibration: Calibration | None = None  # the demonstration's (its table points are the fiducials)
    fiducials: FiducialLayout | None = None  # the markers it was computed from, to recalibrate a moved camera
    warnings: tuple[str, ...] = ()  # what looked wrong in the demonstration but did not stop learning
    lens: Lens | None = None  # the lens its camera's images were undistorted for; a new image of it needs the same

    @property
    def canvas(self) -> Canvas:
        """The table canvas every view of the demonstration (and of reproduction) is drawn on."""
        return self.views[0].canvas

    def calibrator(self):
        """How to calibrate a new image: from the markers or fiducials it shows (the camera may
        have moved), or, without a known layout, with the demonstration's calibration
        (:func:`vsl.camera.calibrators.calibrator_for`)."""
        from vsl.camera.calibrators import calibrator_for

        return calibrator_for(self.fiducials, self.calibration)

    @property
    def fiducial_points(self) -> np.ndarray | None:
        """Where the calibration's reference points lie on the table (no landmark is there)."""
        return self.calibration.table_points if self.calibration is not None else None

    def picked_from(self, op: LearnedOperation, tol: Tolerances = DEFAULT) -> int | None:
        """The latest earlier operation that put down the object ``op`` picks up (the same
        object moved again, as the small disk of the tower of Hanoi), or None for an object
        that no earlier operation touched."""
        for earlier in reversed(self.operations[:op.index - 1]):
            if np.linalg.norm(earlier.place.centre - op.pick.centre) < tol.same_place and \
                    abs(earlier.place.top - op.pick.top) < tol.same_height:
                return earlier.index
        return None

    def save(self, folder: str | os.PathLike) -> Path:
        """Write what was learned to ``folder`` (:mod:`vsl.learning.saved`); :meth:`load` reads it back."""
        from vsl.learning.saved import save_learned

        return save_learned(self, folder)

    @classmethod
    def load(cls, folder: str | os.PathLike) -> "LearnedTask":
        """Read a folder that :meth:`save` wrote."""
        from vsl.learning.saved import load_learned

        return load_learned(folder)

    def to_dict(self) -> dict:
        """A summary of what was learned, as JSON (``vsl learn --json``); :meth:`save` keeps it all."""
        ops = []
        for op in self.operations:
            ops.append({
                "operation": op.index,
                "pick": {**op.pick.to_dict(), "grasp_z": op.pick.top - op.thickness / 2},
                "place": {**op.place.to_dict(), "release_z": op.place.top - op.thickness / 2},
                "rotation_deg": math.degrees(op.rotation),
                "thickness": op.thickness,
                "thickness_sd": op.thickness_sd,
                "thickness_from": op.thickness_from,
                "object_feature_matches": int(len(op.object_matches[0])),
                "pre_frame": op.pre_observation.frame,
                "post_frame": op.post_observation.frame,
                "seconds": op.seconds,
            })
        return {"format": "vsl-learned/1", "biggest_object": self.biggest_object, "operations": ops,
                "seconds": self.seconds}


# ------------------------------------------------------------------------- learning

@dataclass(frozen=True, eq=False)
class OperationParts:
    """What one operation's two images say, before its observations are made (they need every
    operation's sizes)."""

    index: int
    pick: Footprint
    place: Footprint
    rotation: float
    thickness: float
    change: Change
    pick_region: Region
    place_region: Region
    pairs: tuple[np.ndarray, np.ndarray]
    seconds: float
    turn_seen: bool = False  # the object's pixels (too few features agree) said how it turned
    thickness_sd: float | None = None  # how well the thickness is known (m; None: as well as depth says)
    thickness_from: str = "depth"  # what says how thick it is (a key of vsl.perception.heights.EVIDENCE)


def learn_operation(i: int, pre: TopView, post: TopView, params: LearnParams) -> OperationParts:
    """Learn one operation from its pre- and post-action views."""
    t0 = time.perf_counter()
    change = detect_changes(pre, post, params.change)
    pick_region, place_region = split_regions(i, pre, post, change, params)
    pick_face, pick_top = top_face(pre, pick_region.mask, params.top_band, params.top_percentile)
    place_face, place_top = top_face(post, place_region.mask, params.top_band, params.top_percentile)
    pick, place = face_footprint(pre, pick_face, pick_top), face_footprint(post, place_face, place_top)
    t, n_inl, pairs = object_transform(pre, post, pick_region.mask, place_region.mask, params)
    # the features say how the object turned where enough agree and the outline allows it; the
    # place footprint's axis (known modulo its symmetry) is the more precise angle where one is
    # close (:func:`vsl.learning.turns.axis_near`); else its pixels may say
    feature_turn = decompose(t).theta if t is not None and n_inl >= params.min_turn_inliers else None
    place, seen = object_turn(pre, post, (pick_region.mask, place_region.mask), (pick_face, place_face),
                              (pick, place), feature_turn, params)
    rotation = wrap_angle(place.yaw - pick.yaw)
    if pre.height is not None and post.height is not None:
        thickness, sd, evidence = max(params.min_thickness, pick.top - post.height_at(pick.centre)), None, "depth"
    else:  # (with the camera's pose, heights_without_depth tells from the images)
        thickness, sd, evidence = params.default_thickness, params.heights.guess_sigma, "guess"
    log.info("operation %d: picked at (%.1f, %.1f) mm, placed at (%.1f, %.1f) mm, turned %.1f deg; %d features agree",
             i, 1000 * pick.centre[0], 1000 * pick.centre[1], 1000 * place.centre[0], 1000 * place.centre[1],
             math.degrees(wrap_angle(rotation)), n_inl)
    return OperationParts(i, pick, place, wrap_angle(rotation), thickness, change, pick_region, place_region, pairs,
                          time.perf_counter() - t0, seen, sd, evidence)


def _min_frame(view: TopView, anchor: np.ndarray, side: float, exclude: np.ndarray | None, need: int,
               limit: float, height: float, growth: float) -> tuple[float, Features]:
    """The smallest frame around ``anchor`` (growing by ``growth``) holding ``need`` features, and those."""
    while True:
        half = side / 2
        seen = view.plane_xy(np.array([[anchor[0] - half, anchor[1] + half], [anchor[0] + half, anchor[1] - half]]),
                             np.array([height, height]))
        (c0, r0), (c1, r1) = view.to_pixels(seen)
        m = FRAME_MARGIN_PX
        feats = view.features_in_pixels(int(c0) - m, int(r0) - m, int(c1) + m + 1, int(r1) + m + 1)
        if exclude is not None and len(feats):
            feats = feats.subset(~features_mask(view, feats, exclude))
        core = at_height(view, feats, height).within(anchor, half)
        if len(core) >= need or side >= limit:
            return side, core
        side *= growth


def _with_observations(p: OperationParts, pre: TopView, moved: np.ndarray, biggest: float, world_side: float,
                       params: LearnParams) -> LearnedOperation:
    """The operation with its pre-pick observation (the object) and pre-place observation (the
    place's context before the object arrived, without what is moved later)."""
    t1 = time.perf_counter()
    obj_side = max(p.pick.size) * params.object_margin
    obj_core = at_height(pre, features_in(pre, dilate(p.pick_region.mask, params.region_margin_px)), p.pick.top)
    pre_obs = Observation(p.index, "pre", pre, p.pick.centre, p.pick.top, biggest, obj_side, obj_core, None, None,
                          p.pick.polygon)
    support = p.place.top - p.thickness
    side, ctx = _min_frame(pre, p.place.centre, obj_side, moved, params.place_min_features, world_side, support,
                           params.frame_growth)
    post_obs = Observation(p.index, "post", pre, p.place.centre, support, params.place_frame_factor * biggest, side,
                           ctx, exclude=moved)
    return LearnedOperation(p.index, p.pick, p.place, p.rotation, p.thickness, pre_obs, post_obs, p.change,
                            p.pick_region, p.place_region, p.pairs, p.seconds + time.perf_counter() - t1,
                            p.thickness_sd, p.thickness_from)


def learn(demo: Demonstration, params: LearnParams | None = None) -> LearnedTask:
    """Learn every operation of ``demo`` from its images; see the module docstring."""
    params = params or LearnParams()
    t0 = time.perf_counter()
    if demo.calibration.intrinsics is not None:
        try:  # a calibration the camera's intrinsics cannot explain is the demonstration's fault: say whose
            demo.calibration.camera_pose()
        except CalibrationError as e:
            where = demo.root / "demo.json" if demo.root is not None else "the demonstration"
            raise CalibrationError(f"{where}: calibration: {e}") from None
    canvas = table_canvas(demo.calibration, params.resolution, max_height=params.max_height)
    # each operation's pre and post views; an operation whose pre-action image is the one
    # after the previous operation shares that view
    views: list[TopView] = []
    pairs = []
    last = None  # (snapshot, view) of the previous post-action image
    warnings = []
    for k, op in enumerate(demo.operations):
        if last is not None and _same_frame(op.pre, last[0]):
            pre = last[1]
        else:
            pre = TopView.from_snapshot(op.pre, demo.calibration_of(op.pre), canvas)
            views.append(pre)
            if last is not None and detect_changes(last[1], pre, params.change).regions:
                warnings.append(f"operation {k + 1}'s pre-action image differs from operation {k}'s post-action "
                                "image: something moved between the two operations, or pre and post are swapped")
        post = TopView.from_snapshot(op.post, demo.calibration_of(op.post), canvas)
        views.append(post)
        pairs.append((pre, post))
        last = (op.post, post)
    parts = [learn_operation(k + 1, pre, post, params) for k, (pre, post) in enumerate(pairs)]
    if any(v.height is None for v in views) and all(v.camera is not None for v in views):
        parts = heights_without_depth(parts, pairs, params)
    biggest = max(max(p.pick.size) for p in parts)
    world_side = max(canvas.xmax - canvas.xmin, canvas.ymax - canvas.ymin)
    # Objects that the tutor moves later are not part of any place's context: at
    # operation i each of them still lies in the pick region of its next operation j >= i.
    later = np.zeros(parts[-1].pick_region.mask.shape, bool)
    movers = []
    for p in reversed(parts):
        later = later | p.pick_region.mask
        movers.append(later)
    movers.reverse()
    ops = [_with_observations(p, pre, dilate(moving, params.mover_margin_px), biggest, world_side, params)
           for p, (pre, _), moving in zip(parts, pairs, movers)]
    return LearnedTask(tuple(ops), biggest, tuple(views), time.perf_counter() - t0, demo.calibration,
                       _layout(demo), tuple(warnings), demo.lens)


def _same_frame(a, b) -> bool:
    """Whether two snapshots are one camera frame: the same object, the same file, or equal images."""
    if a is b:
        return True
    pa, pb = getattr(a, "rgb_path", None), getattr(b, "rgb_path", None)
    if pa is not None and pa == pb:
        return True
    return bool(np.array_equal(a.rgb, b.rgb))


def _layout(demo: Demonstration) -> FiducialLayout | None:
    """The marker layout its images were calibrated from, or the fiducial layout a
    demonstration names in its source, if any."""
    if demo.markers is not None:
        return demo.markers
    data = demo.source.get("fiducials") if isinstance(demo.source, dict) else None
    if data is None:
        return None
    try:
        return FiducialLayout.from_dict(data)
    except VslError:
        return None
