"""Tip trajectories in the base frame: line, circle, polygon, a smooth path through waypoints.

Positions in [m], times in [s]. Orientation is constant (the start's) unless an end rotation
(line, circle) or per-waypoint rotations (waypoints) are given; then it is interpolated on
SO(3). Twists are [pdot; w] of the tip origin in base axes, matching ``robot.J``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..se3 import so3_exp, so3_log, so3_right_jacobian
from .base import TaskSample, TaskTrajectory, TrajectoryError
from .profiles import get_profile

__all__ = ["Line", "Circle", "Polygon", "Waypoints", "regular_polygon"]


def _vector(x: Sequence[float] | np.ndarray, size: int, what: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if a.shape != (size,):
        raise TrajectoryError(f"{what}: expected shape ({size},), got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise TrajectoryError(f"{what}: values must be finite, got {a}")
    return a


def _rotation(R: np.ndarray, what: str) -> np.ndarray:
    R = np.asarray(R, dtype=float)
    if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6) or np.linalg.det(R) <= 0:
        raise TrajectoryError(f"{what}: expected a 3x3 rotation matrix, got {R!r}")
    return R


def _transform(g: np.ndarray, what: str) -> np.ndarray:
    g = np.asarray(g, dtype=float)
    if g.shape != (4, 4):
        raise TrajectoryError(f"{what}: expected a 4x4 transform, got shape {g.shape}")
    _rotation(g[:3, :3], what)
    return g


def _positive(x: float, what: str) -> float:
    x = float(x)
    if not (x > 0.0 and math.isfinite(x)):
        raise TrajectoryError(f"{what}: expected a positive finite number, got {x}")
    return x


def _plane(normal: Sequence[float], toward: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal (u, v) spanning the plane normal to ``normal``; u is ``toward`` projected."""
    n = _vector(normal, 3, "normal")
    n = n / np.linalg.norm(n)
    t = _vector(toward, 3, "toward")
    u = t - (t @ n) * n
    if np.linalg.norm(u) < 1e-9:
        raise TrajectoryError("toward: must not be parallel to the plane normal")
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


class _Orientation:
    """R(s) = R0 exp(s phi) with phi = log(R0^T R1): rotation about one fixed axis."""

    def __init__(self, R0: np.ndarray, R1: np.ndarray | None):
        self.R0 = R0
        self.phi = np.zeros(3) if R1 is None else so3_log(R0.T @ R1)
        self.axis_world = R0 @ self.phi  # angular velocity per unit sdot, in base axes
        self.constant = R1 is None or float(self.phi @ self.phi) == 0.0

    def at(self, s: float, sd: float, sdd: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self.constant:
            return self.R0, np.zeros(3), np.zeros(3)
        return self.R0 @ so3_exp(s * self.phi), sd * self.axis_world, sdd * self.axis_world


def _sample(R: np.ndarray, p: np.ndarray, v: np.ndarray, a: np.ndarray, w: np.ndarray, alpha: np.ndarray) -> TaskSample:
    g = np.eye(4)
    g[:3, :3] = R
    g[:3, 3] = p
    return TaskSample(g, np.concatenate((v, w)), np.concatenate((a, alpha)))


class Line(TaskTrajectory):
    """Straight line from the start pose's position to ``end`` [m] in ``duration`` [s].

    The speed follows ``profile`` (default: the labs' triangular velocity profile). The
    orientation stays the start's, or turns to ``end_rotation`` with the same profile.
    """

    def __init__(self, start: np.ndarray, end: Sequence[float], duration: float = 5.0,
                 profile: str = "triangular", end_rotation: np.ndarray | None = None):
        start = _transform(start, "start")
        self.p0 = start[:3, 3].copy()
        self.p1 = _vector(end, 3, "end")
        self.duration = _positive(duration, "duration")
        self._profile = get_profile(profile)
        self._R = _Orientation(start[:3, :3].copy(), None if end_rotation is None else _rotation(end_rotation, "end_rotation"))

    def sample(self, t: float) -> TaskSample:
        s, sd, sdd = self._profile(t, self.duration)
        d = self.p1 - self.p0
        R, w, alpha = self._R.at(s, sd, sdd)
        return _sample(R, self.p0 + s * d, sd * d, sdd * d, w, alpha)


class Circle(TaskTrajectory):
    """One full circle of ``radius`` [m] through the start position, in ``duration`` [s].

    The circle lies in the plane through the start with normal ``normal`` (default: base z,
    a horizontal circle) and runs counter-clockwise about it; its centre is ``radius`` from
    the start against ``toward`` (projected on the plane). The angle follows ``profile``
    from 0 to 2 pi, so the tip starts and stops at rest.
    """

    def __init__(self, start: np.ndarray, radius: float = 0.1, duration: float = 10.0,
                 normal: Sequence[float] = (0.0, 0.0, 1.0), toward: Sequence[float] = (1.0, 0.0, 0.0),
                 profile: str = "triangular", end_rotation: np.ndarray | None = None):
        start = _transform(start, "start")
        self.radius = _positive(radius, "radius")
        self.duration = _positive(duration, "duration")
        self.u, self.v = _plane(normal, toward)
        self.center = start[:3, 3] - self.radius * self.u
        self._profile = get_profile(profile)
        self._R = _Orientation(start[:3, :3].copy(), None if end_rotation is None else _rotation(end_rotation, "end_rotation"))

    def sample(self, t: float) -> TaskSample:
        s, sd, sdd = self._profile(t, self.duration)
        th, thd, thdd = 2.0 * math.pi * s, 2.0 * math.pi * sd, 2.0 * math.pi * sdd
        c, sn = math.cos(th), math.sin(th)
        radial = c * self.u + sn * self.v
        tangent = -sn * self.u + c * self.v
        r = self.radius
        R, w, alpha = self._R.at(s, sd, sdd)
        return _sample(R, self.center + r * radial, r * thd * tangent, r * thdd * tangent - r * thd * thd * radial, w, alpha)


class Polygon(TaskTrajectory):
    """Straight edges through ``vertices`` [m] (k x 3), back to the first when ``closed``.

    Each edge is traversed rest-to-rest with ``profile`` (the tip stops at every corner, so
    the velocity is continuous); edge durations are proportional to edge lengths and sum
    to ``duration`` [s]. The orientation is held at ``rotation``. ``times`` [s]: when
    the tip is at each vertex (edge k runs from times[k] to times[k + 1]).
    """

    def __init__(self, vertices: np.ndarray, rotation: np.ndarray, duration: float = 10.0,
                 closed: bool = True, profile: str = "triangular"):
        V = np.asarray(vertices, dtype=float)
        if V.ndim != 2 or V.shape[1] != 3 or V.shape[0] < 2:
            raise TrajectoryError(f"vertices: expected shape (k, 3) with k >= 2, got {V.shape}")
        self.vertices = V
        self.rotation = _rotation(rotation, "rotation")
        self.duration = _positive(duration, "duration")
        ends = np.vstack((V[1:], V[:1])) if closed else V[1:]
        self._starts = V[: len(ends)]
        self._deltas = ends - self._starts
        lengths = np.linalg.norm(self._deltas, axis=1)
        if np.any(lengths < 1e-12):
            raise TrajectoryError("vertices: consecutive vertices must differ")
        self.times = np.concatenate(([0.0], np.cumsum(lengths) / lengths.sum() * self.duration))
        self._profile = get_profile(profile)
        self._zero3 = np.zeros(3)

    def sample(self, t: float) -> TaskSample:
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        k = min(max(k, 0), len(self._deltas) - 1)
        t0, t1 = self.times[k], self.times[k + 1]
        s, sd, sdd = self._profile(t - t0, t1 - t0)
        d = self._deltas[k]
        z = self._zero3
        return _sample(self.rotation, self._starts[k] + s * d, sd * d, sdd * d, z, z)


def regular_polygon(start: np.ndarray, sides: int, side_length: float, duration: float = 10.0,
                    normal: Sequence[float] = (0.0, 0.0, 1.0), toward: Sequence[float] = (1.0, 0.0, 0.0),
                    profile: str = "triangular") -> Polygon:
    """Closed regular polygon (triangle: sides=3, square: 4) with one vertex at the start pose.

    Vertices run counter-clockwise about ``normal``; the centre lies against ``toward`` from
    the start, as for :class:`Circle`. The orientation is held at the start's.
    """
    start = _transform(start, "start")
    if int(sides) != sides or sides < 3:
        raise TrajectoryError(f"sides: expected an integer >= 3, got {sides}")
    side_length = _positive(side_length, "side_length")
    u, v = _plane(normal, toward)
    rho = side_length / (2.0 * math.sin(math.pi / sides))
    center = start[:3, 3] - rho * u
    ang = 2.0 * math.pi * np.arange(sides) / sides
    vertices = center + rho * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)
    return Polygon(vertices, start[:3, :3], duration=duration, closed=True, profile=profile)


class _ClampedCubicSpline:
    """C2 cubic spline through (times, values) with zero velocity at both ends."""

    def __init__(self, times: np.ndarray, values: np.ndarray):
        h = np.diff(times)
        k = len(times)
        slopes = np.zeros_like(values)
        if k > 2:
            # Interior C2 conditions on the knot velocities d_i (d_0 = d_{k-1} = 0).
            A = np.zeros((k - 2, k - 2))
            rhs = np.zeros((k - 2, values.shape[1]))
            delta = np.diff(values, axis=0) / h[:, None]
            for i in range(1, k - 1):
                r = i - 1
                A[r, r] = 2.0 * (1.0 / h[i - 1] + 1.0 / h[i])
                if r > 0:
                    A[r, r - 1] = 1.0 / h[i - 1]
                if r < k - 3:
                    A[r, r + 1] = 1.0 / h[i]
                rhs[r] = 3.0 * (delta[i - 1] / h[i - 1] + delta[i] / h[i])
            slopes[1:-1] = np.linalg.solve(A, rhs)
        self.times, self.values, self.slopes = times, values, slopes

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ts = self.times
        if t <= ts[0]:
            return self.values[0], np.zeros_like(self.values[0]), np.zeros_like(self.values[0])
        if t >= ts[-1]:
            return self.values[-1], np.zeros_like(self.values[0]), np.zeros_like(self.values[0])
        i = min(int(np.searchsorted(ts, t, side="right")) - 1, len(ts) - 2)
        h = ts[i + 1] - ts[i]
        u = (t - ts[i]) / h
        y0, y1 = self.values[i], self.values[i + 1]
        m0, m1 = self.slopes[i] * h, self.slopes[i + 1] * h
        # Cubic Hermite basis and its derivatives in u.
        u2, u3 = u * u, u * u * u
        y = (2 * u3 - 3 * u2 + 1) * y0 + (u3 - 2 * u2 + u) * m0 + (-2 * u3 + 3 * u2) * y1 + (u3 - u2) * m1
        yd = ((6 * u2 - 6 * u) * y0 + (3 * u2 - 4 * u + 1) * m0 + (-6 * u2 + 6 * u) * y1 + (3 * u2 - 2 * u) * m1) / h
        ydd = ((12 * u - 6) * y0 + (6 * u - 4) * m0 + (-12 * u + 6) * y1 + (6 * u - 2) * m1) / (h * h)
        return y, yd, ydd


class Waypoints(TaskTrajectory):
    """A smooth (C2) path through waypoint poses (k x 4 x 4), at rest at the first and last.

    Positions follow a clamped cubic spline in time; orientations a clamped cubic spline of
    rotation vectors phi_i = log(R_0^T R_i), with R(t) = R_0 exp(phi(t)) (each R_i must be
    within pi of R_0). ``times`` [s] default to equal spacing over ``duration``. The angular
    velocity is exact (R_0 exp(phi) Jr(phi) phidot); its derivative adds the time derivative
    of Jr, taken by a central difference along phidot (relative error ~1e-9).
    """

    def __init__(self, poses: Sequence[np.ndarray], duration: float = 10.0, times: Sequence[float] | None = None):
        gs = [_transform(g, f"poses[{i}]") for i, g in enumerate(poses)]
        if len(gs) < 2:
            raise TrajectoryError(f"poses: expected at least 2 waypoints, got {len(gs)}")
        self.duration = _positive(duration, "duration")
        if times is None:
            ts = np.linspace(0.0, self.duration, len(gs))
        else:
            ts = np.asarray(times, dtype=float)
            if ts.shape != (len(gs),) or ts[0] != 0.0 or np.any(np.diff(ts) <= 0) or abs(ts[-1] - self.duration) > 1e-12:
                raise TrajectoryError(f"times: expected {len(gs)} increasing values from 0 to duration={self.duration}, got {ts}")
        self.poses = gs
        self.R0 = gs[0][:3, :3].copy()
        phis = np.array([so3_log(self.R0.T @ g[:3, :3]) for g in gs])
        self._pos = _ClampedCubicSpline(ts, np.array([g[:3, 3] for g in gs]))
        self._rot = _ClampedCubicSpline(ts, phis)
        self._rotating = bool(np.any(phis != 0.0))

    def sample(self, t: float) -> TaskSample:
        p, v, a = self._pos(t)
        if not self._rotating:
            z = np.zeros(3)
            return _sample(self.R0, p, v, a, z, z)
        phi, phid, phidd = self._rot(t)
        Re = so3_exp(phi)
        Jr = so3_right_jacobian(phi)
        wb = Jr @ phid
        h = 1e-6
        dJr = (so3_right_jacobian(phi + h * phid) - so3_right_jacobian(phi - h * phid)) / (2.0 * h)
        wbd = Jr @ phidd + dJr @ phid
        R = self.R0 @ Re
        # w = R wb; wdot = R (wb x wb + wbd) = R wbd.
        return _sample(R, p, v, a, R @ wb, R @ wbd)

