"""The layered camera (sim.rendering): every frame is pixel for pixel one full render of the
world as it is (colour and depth), with the arm in view or not; a world in which nothing moved
gives its last frame again without rendering; the static layer is shared by worlds whose
tables look the same; and the bodies a layer leaves out look as before afterwards."""

import numpy as np
import pybullet as p
import pytest

import sim.rendering as rendering
from sim.camera import project, render
from sim.world import SimWorld
from vsl.geometry import Pose


@pytest.fixture()
def counted(monkeypatch):
    """How many images the renderer was asked for."""
    calls = []
    for name in ("camera_image", "camera_buffers"):
        def counting(spec, client, original=getattr(rendering, name), **kw):
            calls.append(spec)
            return original(spec, client, **kw)
        monkeypatch.setattr(rendering, name, counting)
    rendering.forget_static_layers()
    yield calls
    rendering.forget_static_layers()


def _same(a, b) -> bool:
    return np.array_equal(a.rgb, b.rgb) and np.array_equal(a.depth, b.depth)


def _arm_to(world: SimWorld, pose: Pose) -> None:
    q = world.robot.configuration_for(pose)
    for j, v in enumerate(q):
        p.resetJointState(world.robot.body, j, v, physicsClientId=world.client)


def test_layered_frames_are_full_renders(hanoi_task, counted):
    with SimWorld.create(hanoi_task, with_robot=True) as world:
        world.lay_out_reproduction(np.random.default_rng(3))
        for k, pose in enumerate([None, Pose(0.0, 0.0, 0.10, 0.3), Pose(-0.12, 0.05, 0.06, 1.2)]):
            if pose is not None:
                _arm_to(world, pose)  # the arm in view, over the disks
                world.scene.apply(hanoi_task.demo_operations[k - 1])
            frame = world.observe()
            assert _same(frame, render(world.scene.camera, world.client)), f"frame {k}"
        # the static layer was rendered once; each frame's moving layer, once
        assert len(counted) <= 1 + 3 + 1  # (+1: a frame whose layers tie is rendered whole)


def test_a_world_in_which_nothing_moved_is_not_rendered_again(hanoi_task, counted):
    with SimWorld.create(hanoi_task, with_robot=True) as world:
        world.lay_out_reproduction(np.random.default_rng(0))
        first = world.observe()
        n = len(counted)
        first.rgb[:] = 0  # whoever got a frame may write into it
        again = world.observe()
        assert len(counted) == n
        assert _same(again, render(world.scene.camera, world.client))
        world.scene.set_pose("small", Pose(0.1, 0.12, 0.02, 0.5))  # the tutor's hand
        moved = world.observe()
        assert len(counted) > n and not np.array_equal(moved.rgb, again.rgb)
        assert _same(moved, render(world.scene.camera, world.client))


def test_worlds_whose_tables_look_the_same_share_the_static_layer(hanoi_task, counted):
    frames = []
    for _ in range(2):
        with SimWorld.create(hanoi_task, with_robot=False) as world:
            world.lay_out_demonstration(np.random.default_rng(0))
            frames.append(world.observe())
            assert _same(frames[-1], render(world.scene.camera, world.client))
    assert _same(frames[0], frames[1])
    assert len(counted) == 4  # the table's and fiducials' layer, the landmarks' layer, two moving layers
    with SimWorld.create(hanoi_task, with_robot=False) as world:
        world.lay_out_reproduction(np.random.default_rng(0))  # the bases elsewhere: only they are rendered anew
        assert _same(world.observe(), render(world.scene.camera, world.client))
    assert len(counted) <= 4 + 2 + 1  # (+1: landmark and table layers that tie are rendered whole)


def test_the_bodies_a_layer_leaves_out_look_as_before(hanoi_task, counted):
    with SimWorld.create(hanoi_task, with_robot=True) as world:
        world.lay_out_reproduction(np.random.default_rng(1))
        _arm_to(world, Pose(0.05, 0.0, 0.08, 0.0))
        before = [p.getVisualShapeData(b, physicsClientId=world.client)
                  for b in range(p.getNumBodies(physicsClientId=world.client))]
        full = render(world.scene.camera, world.client)
        world.observe()
        after = [p.getVisualShapeData(b, physicsClientId=world.client)
                 for b in range(p.getNumBodies(physicsClientId=world.client))]
        assert before == after
        assert _same(full, render(world.scene.camera, world.client))


def _link_boxes(world: SimWorld) -> list[tuple[float, float, float, float]]:
    """Each arm link's mesh box as projected into the image (the rectangle around its corners)."""
    c, body, spec = world.client, world.robot.body, world.scene.camera
    out = []
    for shape in p.getVisualShapeData(body, physicsClientId=c):
        link, box = shape[1], rendering._mesh_box(shape[4].decode())
        if link == -1:
            com = p.getBasePositionAndOrientation(body, physicsClientId=c)
            frame = p.multiplyTransforms(*com, *p.invertTransform(*p.getDynamicsInfo(body, -1, physicsClientId=c)[3:5]))
        else:
            state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=c)
            frame = (state[4], state[5])
        pos, orn = p.multiplyTransforms(*frame, shape[5], shape[6])
        rot = np.array(p.getMatrixFromQuaternion(orn)).reshape(3, 3)
        uv = project(spec, box @ rot.T + np.asarray(pos))
        out.append((uv[:, 0].min(), uv[:, 0].max(), uv[:, 1].min(), uv[:, 1].max()))
    return out


def test_what_is_out_of_view_draws_no_pixel_and_the_arm_is_where_its_boxes_say(hanoi_task):
    with SimWorld.create(hanoi_task, with_robot=True) as world:
        c, arm, spec = world.client, world.robot.body, world.scene.camera
        others = [b for b in range(p.getNumBodies(physicsClientId=c)) if b != arm]
        assert rendering.out_of_view(c, arm, spec)  # at rest, behind the bottom edge of the image
        rng = np.random.default_rng(2)
        seen = unseen = 0
        for k in range(24):
            if k % 2:
                q = rng.uniform(world.robot.kinematics.lower, world.robot.kinematics.upper)
            else:
                q = world.robot.configuration_for(Pose(float(rng.uniform(-0.25, 0.25)), float(rng.uniform(-0.15, 0.2)),
                                                       float(rng.uniform(0.02, 0.3)), float(rng.uniform(-3, 3))))
                if q is None:
                    continue
            for j, v in enumerate(q):
                p.resetJointState(arm, j, v, physicsClientId=c)
            with rendering._Hidden(c, others):
                _, z = rendering.camera_image(spec, c)
            ys, xs = np.nonzero(z < z.max())
            if rendering.out_of_view(c, arm, spec):
                unseen += 1
                assert len(xs) == 0, f"configuration {k}: out of view, yet {len(xs)} pixels"
            else:
                seen += 1
            # every pixel of the arm lies in the boxes the test projects (so their frames are right)
            inside = np.zeros(len(xs), bool)
            for u0, u1, v0, v1 in _link_boxes(world):
                inside |= (xs >= u0) & (xs <= u1) & (ys >= v0) & (ys <= v1)
            assert inside.all(), f"configuration {k}"
        assert seen and unseen


def _pybullet_depth_buffer(d: np.ndarray, near: float = 0.1, far: float = 2.5) -> np.ndarray:
    """PyBullet's conversion of the software renderer's depth to the depth buffer, in its own
    mixed float and double precision (TinyRendererVisualShapeConverter::copyCameraImageData)."""
    f, n = np.float32(far), np.float32(near)
    num = f * (n + d)
    den = 2.0 * np.float64(f) * np.float64(n) + (f * d).astype(np.float64) - (n * d).astype(np.float64)
    return (num.astype(np.float64) / den).astype(np.float32)


def test_depth_values_within_rounding_of_each_other_are_ties():
    # the conversion keeps the order of depths only up to a few units in the last place
    d = np.unique(np.linspace(0.1, 2.5, 3_000_000).astype(np.float32))
    z = _pybullet_depth_buffer(d).astype(np.float64)
    backwards = (np.maximum.accumulate(z) - z) / np.spacing(z.astype(np.float32))
    assert 0 < backwards.max() < rendering.TIE_ULPS
    # so the layers are ambiguous where they come that close and differ, not otherwise
    z_s = np.full((2, 3), 0.9, np.float32)
    rgb_s, rgb_m = np.zeros((2, 3, 3), np.uint8), np.zeros((2, 3, 3), np.uint8)
    z_m = z_s.copy()
    assert not len(rendering._ambiguous(rgb_s, z_s, rgb_m, z_m)[0])  # (the same either way)
    z_m[0, 1] = np.nextafter(np.nextafter(z_s[0, 1], 1), 1)  # two units farther: the depth would differ
    assert rendering._ambiguous(rgb_s, z_s, rgb_m, z_m)[1].tolist() == [1]
    rgb_m[1, 2] = 255  # the colour would differ
    assert rendering._ambiguous(rgb_s, z_s, rgb_m, z_m)[1].tolist() == [1, 2]
    z_m[:] = np.float32(0.9) + np.float32(1e-5)
    assert not len(rendering._ambiguous(rgb_s, z_s, rgb_m, z_m)[0])
