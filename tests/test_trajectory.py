"""Numbers of the section 4.4.3 trajectory generator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsl.errors import VslError
from vsl.geometry import Pose
from vsl.execution.trajectory import (
    LIFT_H0,
    PickPlaceTrajectory,
    Segment,
    TrajectoryParams,
    Waypoint,
    cubic_coefficients,
    cubic_time_scaling,
    cubic_time_scaling_rate,
    lift_profile,
    pick_and_place_trajectory,
    segment,
    trapezoidal_profile,
)


def test_cubic_coefficients_meet_boundary_conditions():
    c = cubic_coefficients(0.3, -0.1, 0.5, -0.2)
    a0, a1, a2, a3 = c
    assert a0 + a1 + a2 + a3 == pytest.approx(-0.1)
    assert a0 == pytest.approx(0.3)
    assert a1 == pytest.approx(0.5)
    assert a1 + 2 * a2 + 3 * a3 == pytest.approx(-0.2)


def test_cubic_coefficients_rest_to_rest_is_smoothstep():
    np.testing.assert_allclose(cubic_coefficients(0.0, 1.0), [0.0, 0.0, 3.0, -2.0])


def test_lift_is_zero_at_ends_and_h_in_the_middle():
    h = 0.1
    for kappa in (0.5, 1.0, 2.0, 4.0):
        lift = lift_profile(np.array([0.0, 0.5, 1.0]), h, kappa)
        assert lift[0] == pytest.approx(0.0, abs=1e-12)
        assert lift[1] == pytest.approx(h, abs=1e-15)
        assert lift[2] == pytest.approx(0.0, abs=1e-12)
    assert LIFT_H0 == pytest.approx(2 * math.tanh(1.0))


def test_lift_is_symmetric_nonnegative_and_peaks_in_the_middle():
    s = np.linspace(0.0, 1.0, 201)
    lift = lift_profile(s, 0.08, 2.0)
    np.testing.assert_allclose(lift, lift[::-1], atol=1e-12)
    assert np.all(lift >= 0.0)
    assert np.argmax(lift) == 100
    assert np.all(np.diff(lift[:101]) > 0.0)


def test_larger_curvature_gives_flatter_top():
    s = np.array([0.25])
    assert lift_profile(s, 0.1, 4.0)[0] > lift_profile(s, 0.1, 2.0)[0] > lift_profile(s, 0.1, 1.0)[0]


def test_cubic_time_scaling_endpoints_and_zero_end_rates():
    T = 1.7
    assert cubic_time_scaling(0.0, T) == 0.0
    assert cubic_time_scaling(T, T) == 1.0
    assert cubic_time_scaling(T / 2, T) == pytest.approx(0.5)
    assert cubic_time_scaling_rate(0.0, T) == 0.0
    assert cubic_time_scaling_rate(T, T) == 0.0
    # The analytic rate matches a finite difference, and s is monotone.
    t = np.linspace(0.0, T, 1001)
    s = cubic_time_scaling(t, T)
    assert np.all(np.diff(s) >= 0.0)
    np.testing.assert_allclose(np.gradient(s, t)[1:-1], cubic_time_scaling_rate(t, T)[1:-1], atol=1e-4)
    eps = 1e-4
    assert cubic_time_scaling(eps, T) / eps < 1e-3
    assert (1.0 - cubic_time_scaling(T - eps, T)) / eps < 1e-3


def test_trapezoid_hits_end_exactly_with_bounded_acceleration():
    T, th0, th1, frac = 1.2, 0.3, -1.1, 0.25
    t = np.linspace(0.0, T, 2401)
    th = trapezoidal_profile(t, T, th0, th1, frac)
    assert th[0] == th0
    assert th[-1] == th1
    assert trapezoidal_profile(T + 1.0, T, th0, th1, frac) == th1
    assert np.all(np.diff(th) <= 0.0)  # monotone towards th1
    dt = t[1] - t[0]
    rate = np.diff(th) / dt
    acc = np.diff(rate) / dt
    ta = frac * T
    cruise = (th1 - th0) / (T - ta)
    assert np.max(np.abs(rate)) <= abs(cruise) * (1 + 1e-6)
    assert np.max(np.abs(acc)) <= abs(cruise / ta) * 1.01
    # Cruise phase: constant rate.
    mid = (t[:-1] > ta + 0.01) & (t[:-1] < T - ta - 0.01)
    np.testing.assert_allclose(rate[mid], cruise, rtol=1e-6)
    # Starts and ends at rest.
    assert abs(rate[0]) < abs(cruise) * 0.01
    assert abs(rate[-1]) < abs(cruise) * 0.01


def test_triangular_profile_and_invalid_fraction():
    th = trapezoidal_profile(np.array([0.0, 0.5, 1.0]), 1.0, 0.0, 1.0, 0.5)
    np.testing.assert_allclose(th, [0.0, 0.5, 1.0])
    with pytest.raises(VslError):
        trapezoidal_profile(0.5, 1.0, 0.0, 1.0, 0.6)
    with pytest.raises(VslError):
        trapezoidal_profile(0.5, 0.0, 0.0, 1.0)


def test_segment_endpoints_exact_and_lift_in_the_middle():
    a = Pose(0.0, -0.3, 0.4, 0.0)
    b = Pose(0.1, 0.05, 0.09, 0.5)
    params = TrajectoryParams(lift_height=0.1, curvature=2.0, duration=1.0, samples_per_second=200)
    seg = segment(a, b, params, name="to_pick")
    assert isinstance(seg, Segment) and seg.name == "to_pick"
    first, last = seg.waypoints[0], seg.waypoints[-1]
    assert isinstance(first, Waypoint)
    assert (first.t, first.x, first.y, first.z, first.yaw) == (0.0, a.x, a.y, a.z, a.yaw)
    assert (last.t, last.x, last.y, last.z, last.yaw) == (seg.duration, b.x, b.y, b.z, b.yaw)
    end = seg.at(seg.duration)
    assert (end.x, end.y, end.z, end.yaw) == pytest.approx((b.x, b.y, b.z, b.yaw), abs=1e-12)
    mid = seg.at(seg.duration / 2)
    assert mid.x == pytest.approx((a.x + b.x) / 2)
    assert mid.y == pytest.approx((a.y + b.y) / 2)
    assert mid.z == pytest.approx((a.z + b.z) / 2 + 0.1)
    arr = seg.as_array()
    assert arr.shape == (len(seg.waypoints), 5)
    assert np.all(np.diff(arr[:, 0]) > 0)
    assert len(seg.waypoints) == pytest.approx(seg.duration * 200 + 1, abs=1)


def test_segment_has_zero_velocity_at_both_ends():
    seg = segment(Pose(0.2, -0.1, 0.05, 0.0), Pose(-0.2, 0.15, 0.12, 1.0),
                  TrajectoryParams(duration=1.0, max_speed=10.0, max_yaw_rate=10.0))
    eps = 1e-5
    for t0, t1 in ((0.0, eps), (seg.duration - eps, seg.duration)):
        p0 = np.array(seg.sample(np.array([t0]))[0][1:])
        p1 = np.array(seg.sample(np.array([t1]))[0][1:])
        assert np.all(np.abs(p1 - p0) / eps < 1e-3)


def test_segment_yaw_is_monotone_and_xy_stays_between_ends():
    seg = segment(Pose(0.0, -0.3, 0.4, 0.0), Pose(0.25, 0.2, 0.1, -1.3), TrajectoryParams())
    arr = seg.as_array()
    assert np.all(np.diff(arr[:, 4]) <= 1e-12)
    assert np.all((arr[:, 1] >= -1e-12) & (arr[:, 1] <= 0.25 + 1e-12))
    assert np.all((arr[:, 2] >= -0.3 - 1e-12) & (arr[:, 2] <= 0.2 + 1e-12))
    # Above the straight line between the end heights everywhere.
    line = 0.4 + (0.1 - 0.4) * cubic_time_scaling(arr[:, 0], seg.duration)
    assert np.all(arr[:, 3] >= line - 1e-12)


def test_segment_is_stretched_for_speed_and_yaw_rate_limits():
    params = TrajectoryParams(duration=1.0, max_speed=0.5, max_yaw_rate=2.0, accel_fraction=0.25)
    short = segment(Pose(0, 0, 0.1), Pose(0.1, 0, 0.1), params)
    assert short.duration == pytest.approx(1.0)
    far = segment(Pose(0, 0, 0.1), Pose(0.6, 0, 0.1), params)
    assert far.duration == pytest.approx(1.5 * 0.6 / 0.5)
    turn = segment(Pose(0, 0, 0.1, 0.0), Pose(0, 0, 0.1, math.pi), params)
    assert turn.duration == pytest.approx(math.pi / (0.75 * 2.0))
    rates = np.diff(turn.as_array()[:, 4]) / np.diff(turn.as_array()[:, 0])
    assert np.max(np.abs(rates)) <= 2.0 + 1e-9


def test_segment_slopes_shape_the_path_but_not_the_end_velocity():
    seg = segment(Pose(0, 0, 0.1), Pose(0.2, 0, 0.1), TrajectoryParams(), start_slope=(0.0, 0.3))
    arr = seg.as_array()
    assert np.max(arr[:, 2]) > 0.01  # bends sideways
    assert seg.at(seg.duration).y == pytest.approx(0.0, abs=1e-12)


def test_pick_and_place_cycle():
    rest = Pose(0.0, -0.32, 0.40, 0.0)
    pick = Pose(0.1, 0.05, 0.01, 0.5)
    place = Pose(-0.15, 0.1, 0.03, -0.8)
    params = TrajectoryParams(samples_per_second=50)
    traj = pick_and_place_trajectory(rest, pick, place, params, approach_height=0.08)
    assert isinstance(traj, PickPlaceTrajectory)
    assert traj.pick_hover == Pose(0.1, 0.05, 0.09, 0.5)
    assert traj.place_hover == Pose(-0.15, 0.1, 0.11, -0.8)
    names = [s.name for s in traj.segments]
    assert names == ["to_pick", "to_place", "to_rest"]
    assert traj.to_pick.start == rest and traj.to_pick.end == traj.pick_hover
    assert traj.to_place.start == traj.pick_hover and traj.to_place.end == traj.place_hover
    assert traj.to_rest.start == traj.place_hover and traj.to_rest.end == rest
    # Yaw: 0 -> pick yaw -> place yaw -> 0, each monotone.
    for seg, (y0, y1) in zip(traj.segments, ((0.0, 0.5), (0.5, -0.8), (-0.8, 0.0))):
        yaws = seg.as_array()[:, 4]
        assert yaws[0] == y0 and yaws[-1] == y1
        assert np.all(np.sign(y1 - y0) * np.diff(yaws) >= -1e-12)
    full = traj.as_array()
    assert full[0, 0] == 0.0 and full[-1, 0] == pytest.approx(traj.duration)
    assert np.all(np.diff(full[:, 0]) > 0)
    # Continuous across segment joins.
    assert np.max(np.abs(np.diff(full[:, 1:4], axis=0))) < 0.05


def test_invalid_params_raise_vsl_error():
    with pytest.raises(VslError):
        TrajectoryParams(duration=0.0)
    with pytest.raises(VslError):
        TrajectoryParams(curvature=-1.0)
    with pytest.raises(VslError):
        pick_and_place_trajectory(Pose(0, 0, 0.3), Pose(0, 0, 0), Pose(0, 0, 0), approach_height=-0.1)
