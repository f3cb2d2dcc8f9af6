"""The simulated tabletop: physics client, table, fiducials, landmarks, objects, camera, arm.

Ground-truth poses are read here only to place bodies (the tutor, start states) and to
score an episode; learning and reproduction never see them.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as p

from sim.camera import CameraSpec
from sim.meshes import MeshFiles, rectangle, write_prism
from sim.rendering import LayeredCamera, file_digest
from sim.taskspec import TABLE_SIZE, LandmarkSpec, ObjectSpec, Placement, Sample, Shape, TaskSpec
from sim.textures import Look
from vsl.errors import VslError
from vsl.camera.fiducials import FiducialLayout, default_layout
from vsl.geometry import Pose
from vsl.paths import native, os_error
from vsl.records import Snapshot

TABLE_RGBA = (0.80, 0.78, 0.72, 1.0)
OBJECT_FRICTION = 1.0
PAINT_THICKNESS = 0.0008


def _scratch_folder() -> Path:
    """A folder for the scene's meshes and textures, which PyBullet opens by name: in the temporary
    folder (TMPDIR), or, where that folder's name is not UTF-8 (which PyBullet cannot open), in the
    system's own (/tmp, /var/tmp)."""
    for where in (None, "/tmp", "/var/tmp"):
        try:
            folder = tempfile.mkdtemp(prefix="vsl-scene-", dir=where)
        except OSError as e:
            raise os_error(where or tempfile.gettempdir(), e, "make a scratch folder in") from None
        try:
            native(folder, "PyBullet")
            return Path(folder)
        except VslError:
            os.rmdir(folder)
    raise VslError(f"{tempfile.gettempdir()!r}: the temporary folder's name holds bytes that are not UTF-8, which "
                   "PyBullet cannot open; set TMPDIR to another folder")


@dataclass
class Body:
    name: str
    id: int
    kind: str  # "object", "landmark" or "fiducial"
    shape: Shape
    symmetry: float = 2 * math.pi
    look: str = ""  # a digest of the files its visual shape is made of


def _yaw_quat(yaw: float) -> list[float]:
    return list(p.getQuaternionFromEuler([0.0, 0.0, yaw]))


class Scene:
    """One PyBullet world. Pass the client id explicitly; the scene owns what it creates."""

    def __init__(self, client: int, camera: CameraSpec | None = None, fiducials: FiducialLayout | None = None):
        self.client = client
        self.camera = camera or CameraSpec()
        self.fiducials = fiducials or default_layout()
        self.bodies: dict[str, Body] = {}
        self.task: TaskSpec | None = None
        self._scratch = _scratch_folder()
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        p.setTimeStep(1.0 / 240.0, physicsClientId=client)
        half = [TABLE_SIZE[0] / 2, TABLE_SIZE[1] / 2, 0.025]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=TABLE_RGBA, physicsClientId=client)
        self.table = p.createMultiBody(0, col, vis, [0, 0, -0.025], physicsClientId=client)
        self._table_look = f"table {half} {TABLE_RGBA}"
        self._camera: LayeredCamera | None = None
        p.changeDynamics(self.table, -1, lateralFriction=OBJECT_FRICTION, physicsClientId=client)
        self._add_fiducials()

    # -- construction -------------------------------------------------------------
    def _add_fiducials(self) -> None:
        quiet = 0.25
        for m in self.fiducials.markers:
            img = self.fiducials.marker_image(m.id, 240, quiet_zone=quiet)
            side = m.size * (1 + 2 * quiet)
            shape = Shape(rectangle(side, side), PAINT_THICKNESS, True)
            name = f"fiducial{m.id}"
            files = write_prism(self._scratch, name, shape.polygon, shape.height, Look(), top_image=img)
            bid = self._create(files, shape, mass=0.0, solid=False,
                               pose=Pose(m.x, m.y, PAINT_THICKNESS / 2, 0.0))
            self.bodies[name] = Body(name, bid, "fiducial", shape, look=_look(files))

    def _create(self, files, shape: Shape, mass: float, solid: bool, pose: Pose) -> int:
        c = self.client
        vis = p.createVisualShape(p.GEOM_MESH, fileName=native(files.obj, "PyBullet"), physicsClientId=c)
        col = -1
        if solid:
            if shape.is_box:
                span = shape.polygon.max(0) - shape.polygon.min(0)
                col = p.createCollisionShape(p.GEOM_BOX, halfExtents=[span[0] / 2, span[1] / 2, shape.height / 2],
                                             physicsClientId=c)
            else:
                col = p.createCollisionShape(p.GEOM_MESH, fileName=native(files.obj, "PyBullet"), physicsClientId=c)
        bid = p.createMultiBody(mass, col, vis, [pose.x, pose.y, pose.z], _yaw_quat(pose.yaw), physicsClientId=c)
        tex = p.loadTexture(native(files.texture, "PyBullet"), physicsClientId=c)
        p.changeVisualShape(bid, -1, textureUniqueId=tex, rgbaColor=[1, 1, 1, 1], physicsClientId=c)
        if solid:
            p.changeDynamics(bid, -1, lateralFriction=OBJECT_FRICTION, spinningFriction=0.002,
                             rollingFriction=0.0, physicsClientId=c)
        return bid

    def add_landmark(self, spec: LandmarkSpec) -> Body:
        height = spec.shape.height if spec.solid else PAINT_THICKNESS
        shape = Shape(spec.shape.polygon, height, spec.shape.is_box)
        files = write_prism(self._scratch, spec.name, shape.polygon, shape.height, spec.look)
        x, y, yaw = spec.pose
        bid = self._create(files, shape, 0.0, spec.solid, Pose(x, y, height / 2, yaw))
        body = Body(spec.name, bid, "landmark", shape, look=_look(files))
        self.bodies[spec.name] = body
        return body

    def add_object(self, spec: ObjectSpec, pose: Pose | None = None) -> Body:
        files = write_prism(self._scratch, spec.name, spec.shape.polygon, spec.shape.height, spec.look)
        pose = pose or Pose(0.0, 0.0, spec.shape.height / 2, 0.0)
        bid = self._create(files, spec.shape, spec.mass, True, pose)
        body = Body(spec.name, bid, "object", spec.shape, spec.symmetry)
        self.bodies[spec.name] = body
        return body

    @classmethod
    def for_task(cls, client: int, task: TaskSpec, camera: CameraSpec | None = None,
                 fiducials: FiducialLayout | None = None) -> "Scene":
        """A scene with the task's landmarks and objects, objects parked off the workspace."""
        scene = cls(client, camera, fiducials)
        scene.task = task
        try:
            for lm in task.landmarks:
                scene.add_landmark(lm)
            for obj in task.objects:
                scene.add_object(obj)
            scene.reset_layout()
        except BaseException:  # nothing of a scene that could not be built stays in the temporary folder
            scene.close()
            raise
        return scene

    def reset_layout(self) -> None:
        """Landmarks back to the task file's poses, every object parked off the table."""
        for lm in self.task.landmarks:
            x, y, yaw = lm.pose
            self.set_pose(lm.name, Pose(x, y, self.bodies[lm.name].shape.height / 2, yaw))
        for k, obj in enumerate(self.task.objects):
            self.set_pose(obj.name, Pose(-0.6 + 0.12 * (k % 10), 0.44 + 0.07 * (k // 10), obj.shape.height / 2, 0.0))

    # -- ground truth (placing and scoring only) ------------------------------------
    def pose(self, name: str) -> Pose:
        pos, orn = p.getBasePositionAndOrientation(self.bodies[name].id, physicsClientId=self.client)
        yaw = p.getEulerFromQuaternion(orn)[2]
        return Pose(float(pos[0]), float(pos[1]), float(pos[2]), float(yaw))

    def top_z(self, name: str) -> float:
        return self.pose(name).z + self.bodies[name].shape.height / 2

    def tilt(self, name: str) -> float:
        """Angle in radians between the body's up axis and the table normal."""
        _, orn = p.getBasePositionAndOrientation(self.bodies[name].id, physicsClientId=self.client)
        m = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        return float(math.acos(np.clip(m[2, 2], -1.0, 1.0)))

    def set_pose(self, name: str, pose: Pose) -> None:
        """Move a body instantly (the tutor's hand, or laying out a start state; never the arm)."""
        bid = self.bodies[name].id
        p.resetBasePositionAndOrientation(bid, [pose.x, pose.y, pose.z], _yaw_quat(pose.yaw),
                                          physicsClientId=self.client)
        p.resetBaseVelocity(bid, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def settle(self, max_steps: int = 480, tol: float = 1e-3) -> None:
        """Step until every object is at rest (or ``max_steps``)."""
        ids = [b.id for b in self.bodies.values() if b.kind == "object"]
        for k in range(max_steps):
            p.stepSimulation(physicsClientId=self.client)
            if k % 20 == 19:
                moving = False
                for bid in ids:
                    v, w = p.getBaseVelocity(bid, physicsClientId=self.client)
                    if np.linalg.norm(v) > tol or np.linalg.norm(w) > 10 * tol:
                        moving = True
                        break
                if not moving:
                    return

    def target_pose(self, placement: Placement) -> Pose:
        """Where ``placement`` puts its object (or landmark), resting on its support."""
        body = self.bodies[placement.object]
        half = body.shape.height / 2
        if placement.at is not None:
            x, y, yaw = placement.at
            return Pose(x, y, half + 0.0005, yaw)
        ref_name = placement.on or placement.near
        assert ref_name is not None
        ref = self.pose(ref_name)
        dx, dy, dyaw = placement.offset
        c, s = math.cos(ref.yaw), math.sin(ref.yaw)
        x, y = ref.x + c * dx - s * dy, ref.y + s * dx + c * dy
        base = self.top_z(ref_name) if placement.on else 0.0
        return Pose(x, y, base + half + 0.0005, ref.yaw + dyaw)

    def apply(self, placement: Placement, settle: bool = True) -> None:
        self.set_pose(placement.object, self.target_pose(placement))
        if settle:
            self.settle()

    def footprint(self, name: str, pose: Pose | None = None) -> np.ndarray:
        """The body's footprint polygon on the table (ground truth), at ``pose`` or where it is."""
        pose = pose or self.pose(name)
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        poly = self.bodies[name].shape.polygon
        return poly @ np.array([[c, s], [-s, c]]) + np.array([pose.x, pose.y])

    def sample(self, step: Sample, rng: np.random.Generator, attempts: int = 400, restarts: int = 50) -> None:
        """Lay out ``step.names`` at random, non-overlapping poses inside ``step.region``."""
        others = [n for n, b in self.bodies.items() if b.kind != "fiducial" and n not in step.names
                  and self._in_workspace(self.pose(n))]
        fixed = [self.footprint(n) for n in others]
        x0, y0, x1, y1 = step.region
        for _ in range(restarts):
            placed = list(fixed)
            poses = []
            for name in step.names:
                body = self.bodies[name]
                for _ in range(attempts):
                    cand = Pose(float(rng.uniform(x0, x1)), float(rng.uniform(y0, y1)),
                                body.shape.height / 2 + 0.0005, float(rng.uniform(*step.yaw)))
                    poly = self.footprint(name, cand)
                    if poly[:, 0].min() < x0 or poly[:, 0].max() > x1 or poly[:, 1].min() < y0 or poly[:, 1].max() > y1:
                        continue
                    if all(separated(poly, q, step.gap) for q in placed):
                        break
                else:
                    break
                placed.append(poly)
                poses.append((name, cand))
            if len(poses) == len(step.names):
                for name, cand in poses:
                    self.set_pose(name, cand)
                self.settle()
                return
        raise VslError(f"could not lay out {', '.join(step.names)} without overlap in region {step.region}")

    @staticmethod
    def _in_workspace(pose: Pose) -> bool:
        return abs(pose.x) < 0.45 and abs(pose.y) < 0.40

    def lay_out(self, steps, rng: np.random.Generator) -> None:
        """Reset the layout, then apply the placements and samples ``steps`` in order."""
        self.reset_layout()
        for step in steps:
            if isinstance(step, Sample):
                self.sample(step, rng)
            else:
                self.apply(step)

    # -- sensing ------------------------------------------------------------------
    def observe(self) -> Snapshot:
        """The camera's image (:mod:`sim.rendering`: the same pixels as one full render, for less)."""
        if self._camera is None:
            # the table and the fiducials never move, the landmarks only when the tutor moves them
            fixed = [(self.table, self._table_look)] + [(b.id, b.look) for b in self.bodies.values()
                                                        if b.kind == "fiducial"]
            landmarks = [(b.id, b.look) for b in self.bodies.values() if b.kind == "landmark"]
            self._camera = LayeredCamera(self.client, fixed + landmarks, fixed=len(fixed))
        return self._camera.render(self.camera)

    def save(self) -> int:
        return p.saveState(physicsClientId=self.client)

    def restore(self, state: int) -> None:
        p.restoreState(state, physicsClientId=self.client)

    def close(self) -> None:
        shutil.rmtree(self._scratch, ignore_errors=True)


def _look(files: MeshFiles) -> str:
    return file_digest([files.obj, files.obj.with_suffix(".mtl"), files.texture])


def separated(a: np.ndarray, b: np.ndarray, gap: float) -> bool:
    """Whether convex polygons ``a`` and ``b`` are at least ``gap`` apart along some edge normal."""
    for poly in (a, b):
        edges = np.roll(poly, -1, axis=0) - poly
        normals = np.stack([edges[:, 1], -edges[:, 0]], 1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True) + 1e-12
        pa, pb = a @ normals.T, b @ normals.T
        if np.any((pa.min(0) - pb.max(0) >= gap) | (pb.min(0) - pa.max(0) >= gap)):
            return True
    return False
