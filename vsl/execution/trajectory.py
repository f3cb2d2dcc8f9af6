"""Cartesian trajectories for one pick-and-place cycle (section 4.4.3).

A cycle visits three key points: rest -> pick -> place -> rest. Each transfer
between two key points ``A -> B`` is a :class:`Segment` of duration ``T``:

* the path parameter follows a cubic time scaling ``s(t) = 3(t/T)^2 - 2(t/T)^3``,
  so ``s(0) = 0``, ``s(T) = 1`` and ``ds/dt = 0`` at both ends;
* ``x(s)`` and ``y(s)`` are cubic polynomials (eqs. 4.6, 4.7) whose four
  coefficients follow from the start and end positions and the start and end
  slopes ``dx/ds`` (zero by default);
* ``z(s)`` is the straight line between the start and end heights plus the lift
  profile of eq. 4.8, ``h [1 - |atanh(h0 (s - 1/2))|^kappa]``, which raises the
  hand by ``h`` in the middle of the segment and by nothing at its ends;
* the hand yaw follows a trapezoidal velocity profile in time (accelerate,
  cruise, decelerate) from the start yaw to the end yaw.

The vertical descent to the grasp and release points and the lift away from them
belong to the grasp routine of the arm (section 4.4.4); this module only yields
the transfers between the rest pose and the hover poses above pick and place.

Everything here is robot-agnostic numpy: poses are :class:`vsl.geometry.Pose`
values in the table frame (metres, radians).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vsl.errors import VslError
from vsl.geometry import Pose

#: ``h0`` of eq. 4.8. The book calls it an initial height; here it is the scale
#: that makes ``|atanh(h0 (s - 1/2))| = 1`` at ``s = 0`` and ``s = 1``, i.e.
#: ``h0 / 2 = tanh(1)``, so that the lift vanishes exactly at both ends.
LIFT_H0: float = 2.0 * math.tanh(1.0)


@dataclass(frozen=True)
class TrajectoryParams:
    """Tunables of the generated trajectory.

    ``lift_height`` is ``h`` of eq. 4.8 (m above the straight line between the
    segment's end heights, reached at ``s = 1/2``); ``curvature`` is ``kappa``
    (larger: flatter top and steeper flanks; 2 gives a rounded arc). ``duration``
    is the nominal duration of one segment in seconds; a segment is stretched if
    it would otherwise exceed ``max_speed`` (m/s, peak Cartesian speed of the
    straight-line part) or ``max_yaw_rate`` (rad/s, cruise rate of the yaw
    trapezoid). ``samples_per_second`` sets how densely :class:`Segment`
    waypoints are tabulated; ``accel_fraction`` is the share of a segment spent
    accelerating (and again decelerating) the yaw.
    """

    lift_height: float = 0.10
    curvature: float = 2.0
    duration: float = 1.2
    samples_per_second: float = 100.0
    accel_fraction: float = 0.25
    max_speed: float = 0.6
    max_yaw_rate: float = 2.0

    def __post_init__(self) -> None:
        if self.lift_height < 0.0:
            raise VslError(f"TrajectoryParams.lift_height must be >= 0, got {self.lift_height}")
        if self.curvature <= 0.0:
            raise VslError(f"TrajectoryParams.curvature must be > 0, got {self.curvature}")
        if self.duration <= 0.0:
            raise VslError(f"TrajectoryParams.duration must be > 0, got {self.duration}")
        if self.samples_per_second <= 0.0:
            raise VslError(f"TrajectoryParams.samples_per_second must be > 0, got {self.samples_per_second}")
        if not 0.0 < self.accel_fraction <= 0.5:
            raise VslError(f"TrajectoryParams.accel_fraction must be in (0, 0.5], got {self.accel_fraction}")
        if self.max_speed <= 0.0 or self.max_yaw_rate <= 0.0:
            raise VslError("TrajectoryParams.max_speed and max_yaw_rate must be > 0")


@dataclass(frozen=True)
class Waypoint:
    """The desired hand pose at time ``t`` (s, from the start of its segment)."""

    t: float
    x: float
    y: float
    z: float
    yaw: float

    def pose(self) -> Pose:
        return Pose(self.x, self.y, self.z, self.yaw)


def cubic_coefficients(p0: float, p1: float, v0: float = 0.0, v1: float = 0.0) -> np.ndarray:
    """Coefficients ``[a0, a1, a2, a3]`` (ascending powers of ``s``) of eq. 4.6/4.7.

    ``p(s) = a3 s^3 + a2 s^2 + a1 s + a0`` with ``p(0) = p0``, ``p(1) = p1``,
    ``p'(0) = v0`` and ``p'(1) = v1`` (slopes with respect to ``s``).
    """
    d = float(p1) - float(p0)
    return np.array([float(p0), float(v0), 3.0 * d - 2.0 * v0 - v1, -2.0 * d + v0 + v1])


def _polyval(coeffs: np.ndarray, s: np.ndarray) -> np.ndarray:
    a0, a1, a2, a3 = coeffs
    return a0 + s * (a1 + s * (a2 + s * a3))


def lift_profile(s: np.ndarray | float, h: float, kappa: float) -> np.ndarray:
    """Lift of eq. 4.8: ``h [1 - |atanh(h0 (s - 1/2))|^kappa]`` with ``h0 = 2 tanh(1)``.

    Zero at ``s = 0`` and ``s = 1``, ``h`` at ``s = 1/2``, symmetric about the middle;
    ``s`` is clipped to [0, 1].
    """
    s_arr = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    u = np.abs(np.arctanh(LIFT_H0 * (s_arr - 0.5)))
    lift = h * (1.0 - u**kappa)
    # Round-off can leave a tiny negative value at the ends.
    return np.maximum(lift, 0.0) if h >= 0.0 else lift


def cubic_time_scaling(t: np.ndarray | float, T: float) -> np.ndarray:
    """Path parameter ``s(t) = 3 (t/T)^2 - 2 (t/T)^3`` for ``t`` in [0, T] (clipped)."""
    if T <= 0.0:
        raise VslError(f"cubic_time_scaling: duration must be > 0, got {T}")
    r = np.clip(np.asarray(t, dtype=float) / T, 0.0, 1.0)
    return r * r * (3.0 - 2.0 * r)


def cubic_time_scaling_rate(t: np.ndarray | float, T: float) -> np.ndarray:
    """``ds/dt`` of :func:`cubic_time_scaling`: ``6 r (1 - r) / T``, zero at both ends."""
    if T <= 0.0:
        raise VslError(f"cubic_time_scaling_rate: duration must be > 0, got {T}")
    r = np.clip(np.asarray(t, dtype=float) / T, 0.0, 1.0)
    return 6.0 * r * (1.0 - r) / T


def trapezoidal_profile(t: np.ndarray | float, T: float, theta0: float, theta1: float,
                        accel_fraction: float = 0.25) -> np.ndarray:
    """Angle with a trapezoidal velocity profile from ``theta0`` (t = 0) to ``theta1`` (t = T).

    The rate ramps up with constant acceleration for ``ta = accel_fraction * T``,
    cruises at ``(theta1 - theta0) / (T - ta)`` and ramps down over the last
    ``ta``; ``accel_fraction = 0.5`` gives a triangular profile. ``t`` is clipped to
    [0, T], so the profile holds ``theta1`` exactly from ``T`` on.
    """
    if T <= 0.0:
        raise VslError(f"trapezoidal_profile: duration must be > 0, got {T}")
    if not 0.0 < accel_fraction <= 0.5:
        raise VslError(f"trapezoidal_profile: accel_fraction must be in (0, 0.5], got {accel_fraction}")
    tt = np.clip(np.asarray(t, dtype=float), 0.0, T)
    ta = accel_fraction * T
    delta = float(theta1) - float(theta0)
    rate = delta / (T - ta)
    acc = rate / ta
    rising = theta0 + 0.5 * acc * tt**2
    cruise = theta0 + 0.5 * acc * ta**2 + rate * (tt - ta)
    falling = theta1 - 0.5 * acc * (T - tt) ** 2
    out = np.where(tt < ta, rising, np.where(tt > T - ta, falling, cruise))
    return np.where(tt >= T, float(theta1), out)


def segment_duration(start: Pose, end: Pose, params: TrajectoryParams) -> float:
    """Nominal ``params.duration``, stretched to respect the speed and yaw-rate limits."""
    length = math.dist((start.x, start.y, start.z), (end.x, end.y, end.z))
    by_speed = 1.5 * length / params.max_speed  # peak ds/dt of the cubic scaling is 1.5 / T
    by_yaw = abs(end.yaw - start.yaw) / ((1.0 - params.accel_fraction) * params.max_yaw_rate)
    return max(params.duration, by_speed, by_yaw)


@dataclass(frozen=True)
class Segment:
    """One transfer ``start -> end`` of duration ``duration`` (seconds).

    ``at(t)`` evaluates the trajectory exactly at any time; ``waypoints`` holds it
    tabulated at ``samples_per_second`` (first at ``t = 0``, last at ``t = duration``).
    ``xy_slopes`` are ``(dx/ds, dy/ds)`` at the start and at the end.
    """

    name: str
    start: Pose
    end: Pose
    duration: float
    lift_height: float
    curvature: float
    accel_fraction: float
    waypoints: tuple[Waypoint, ...]
    xy_slopes: tuple[tuple[float, float], tuple[float, float]] = ((0.0, 0.0), (0.0, 0.0))

    def _evaluate(self, t: np.ndarray) -> np.ndarray:
        (vx0, vy0), (vx1, vy1) = self.xy_slopes
        s = cubic_time_scaling(t, self.duration)
        x = _polyval(cubic_coefficients(self.start.x, self.end.x, vx0, vx1), s)
        y = _polyval(cubic_coefficients(self.start.y, self.end.y, vy0, vy1), s)
        z = self.start.z + (self.end.z - self.start.z) * s + lift_profile(s, self.lift_height, self.curvature)
        yaw = trapezoidal_profile(t, self.duration, self.start.yaw, self.end.yaw, self.accel_fraction)
        return np.stack([np.clip(t, 0.0, self.duration), x, y, z, yaw], axis=-1)

    def at(self, t: float) -> Waypoint:
        """The desired pose at time ``t`` (clipped to [0, duration])."""
        row = self._evaluate(np.array([float(t)]))[0]
        return Waypoint(*(float(v) for v in row))

    def sample(self, times: np.ndarray) -> np.ndarray:
        """Rows ``(t, x, y, z, yaw)`` at the given times."""
        return self._evaluate(np.asarray(times, dtype=float))

    def as_array(self) -> np.ndarray:
        """The tabulated waypoints as an ``(N, 5)`` array of ``(t, x, y, z, yaw)``."""
        return np.array([[w.t, w.x, w.y, w.z, w.yaw] for w in self.waypoints])


def segment(start: Pose, end: Pose, params: TrajectoryParams | None = None, name: str = "segment",
            start_slope: tuple[float, float] = (0.0, 0.0),
            end_slope: tuple[float, float] = (0.0, 0.0)) -> Segment:
    """Build the segment ``start -> end`` of section 4.4.3 (see the module docstring)."""
    params = params if params is not None else TrajectoryParams()
    duration = segment_duration(start, end, params)
    proto = Segment(name=name, start=start, end=end, duration=duration,
                    lift_height=params.lift_height, curvature=params.curvature,
                    accel_fraction=params.accel_fraction, waypoints=(),
                    xy_slopes=((float(start_slope[0]), float(start_slope[1])),
                               (float(end_slope[0]), float(end_slope[1]))))
    n = max(2, int(math.ceil(duration * params.samples_per_second)) + 1)
    rows = proto.sample(np.linspace(0.0, duration, n))
    waypoints = tuple(Waypoint(*(float(v) for v in row)) for row in rows)
    # Endpoints exactly as given, free of round-off.
    waypoints = (Waypoint(0.0, start.x, start.y, start.z, start.yaw),) + waypoints[1:-1] + (
        Waypoint(duration, end.x, end.y, end.z, end.yaw),)
    return Segment(name=proto.name, start=start, end=end, duration=duration,
                   lift_height=proto.lift_height, curvature=proto.curvature,
                   accel_fraction=proto.accel_fraction, waypoints=waypoints,
                   xy_slopes=proto.xy_slopes)


@dataclass(frozen=True)
class PickPlaceTrajectory:
    """A full cycle: ``to_pick`` (rest -> above pick), ``to_place`` (above pick -> above
    place) and ``to_rest`` (above place -> rest). The vertical moves between
    ``pick_hover`` and ``pick`` and between ``place_hover`` and ``place`` are left to
    the arm's grasp routine."""

    rest: Pose
    pick: Pose
    place: Pose
    pick_hover: Pose
    place_hover: Pose
    to_pick: Segment
    to_place: Segment
    to_rest: Segment

    @property
    def segments(self) -> tuple[Segment, Segment, Segment]:
        return (self.to_pick, self.to_place, self.to_rest)

    @property
    def duration(self) -> float:
        """Total duration of the three transfers (s), without grasp and release."""
        return sum(seg.duration for seg in self.segments)

    def as_array(self) -> np.ndarray:
        """All tabulated waypoints, ``(t, x, y, z, yaw)`` with ``t`` running over the cycle."""
        rows: list[np.ndarray] = []
        offset = 0.0
        for seg in self.segments:
            arr = seg.as_array()
            arr[:, 0] += offset
            rows.append(arr if not rows else arr[1:])
            offset += seg.duration
        return np.concatenate(rows, axis=0)


def pick_and_place_trajectory(rest: Pose, pick: Pose, place: Pose, params: TrajectoryParams | None = None,
                              approach_height: float = 0.08) -> PickPlaceTrajectory:
    """The cycle rest -> pick -> place -> rest through hover poses ``approach_height``
    above pick and place.

    The yaw starts at ``rest.yaw``, turns to ``pick.yaw`` on the way to the pick, to
    ``place.yaw`` on the way to the place and back to ``rest.yaw`` on the way home.
    """
    if approach_height < 0.0:
        raise VslError(f"pick_and_place_trajectory: approach_height must be >= 0, got {approach_height}")
    params = params if params is not None else TrajectoryParams()
    pick_hover = pick.with_z(pick.z + approach_height)
    place_hover = place.with_z(place.z + approach_height)
    return PickPlaceTrajectory(
        rest=rest, pick=pick, place=place, pick_hover=pick_hover, place_hover=place_hover,
        to_pick=segment(rest, pick_hover, params, name="to_pick"),
        to_place=segment(pick_hover, place_hover, params, name="to_place"),
        to_rest=segment(place_hover, rest, params, name="to_rest"),
    )
