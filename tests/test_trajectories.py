"""Trajectories: each sample's twist and acceleration are the time derivatives of its pose.

Derivatives are checked against central finite differences with step H (error O(H^2)
times the third derivative, about 1e-8 here); rest-to-rest ends, vertex and waypoint
passages, and the messages of bad input are checked directly. No robot model needed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.se3 import so3_exp, so3_log
from controllers.trajectories import (Circle, Line, Polygon, Quintic, SampledJointTrajectory, TrajectoryError,
                                      Trapezoidal, Waypoints, quintic, regular_polygon, triangular)

H = 1e-5      # finite-difference step [s]
TOL = 1e-6    # derivative agreement [m/s, rad/s, m/s^2, rad/s^2]


def _start() -> np.ndarray:
    g = np.eye(4)
    g[:3, :3] = so3_exp(np.array([0.3, -0.2, 0.5]))
    g[:3, 3] = [0.5, 0.1, 0.3]
    return g


def _angular_velocity_fd(traj, t: float) -> np.ndarray:
    """w from (R(t+h) R(t-h)^T) = exp(2 h [w]x) to second order."""
    Rp, Rm = traj.sample(t + H).rotation, traj.sample(t - H).rotation
    return so3_log(Rp @ Rm.T) / (2 * H)


def _check_derivatives(traj, times) -> None:
    for t in times:
        s, sp, sm = traj.sample(t), traj.sample(t + H), traj.sample(t - H)
        np.testing.assert_allclose(s.twist[:3], (sp.position - sm.position) / (2 * H), atol=TOL, err_msg=f"pdot t={t}")
        np.testing.assert_allclose(s.twist[3:], _angular_velocity_fd(traj, t), atol=TOL, err_msg=f"w t={t}")
        np.testing.assert_allclose(s.accel, (sp.twist - sm.twist) / (2 * H), atol=1e-5, err_msg=f"accel t={t}")
        R = s.rotation
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)


def _times(T: float, avoid: tuple[float, ...] = ()) -> np.ndarray:
    """Sample times inside (0, T) away from the profile's acceleration jumps."""
    ts = np.linspace(0.013 * T, 0.987 * T, 23)
    return np.array([t for t in ts if all(abs(t - a) > 10 * H for a in avoid)])


@pytest.mark.parametrize("profile", [triangular, quintic])
def test_profiles_are_rest_to_rest_and_differentiate(profile):
    T = 2.0
    assert profile(0.0, T) == (0.0, 0.0, 0.0)
    assert profile(T, T) == (1.0, 0.0, 0.0)
    assert profile(-1.0, T) == (0.0, 0.0, 0.0) and profile(3.0, T) == (1.0, 0.0, 0.0)
    for t in _times(T, (T / 2,)):
        s, sd, sdd = profile(t, T)
        assert 0.0 <= s <= 1.0
        assert sd == pytest.approx((profile(t + H, T)[0] - profile(t - H, T)[0]) / (2 * H), abs=1e-8)
        assert sdd == pytest.approx((profile(t + H, T)[1] - profile(t - H, T)[1]) / (2 * H), abs=1e-6)


def test_triangular_velocity_peaks_at_half_time():
    T = 5.0
    assert triangular(T / 2, T)[1] == pytest.approx(2.0 / T)  # peak ds/dt of a triangle of area 1
    assert triangular(0.1, T)[2] == pytest.approx(4.0 / T ** 2)


def test_line_constant_orientation():
    g0 = _start()
    end = g0[:3, 3] + [0.25, -0.1, 0.05]
    line = Line(g0, end, duration=5.0)
    np.testing.assert_allclose(line.sample(0.0).pose, g0, atol=1e-15)
    np.testing.assert_allclose(line.sample(5.0).position, end, atol=1e-15)
    np.testing.assert_allclose(line.sample(5.0).twist, 0.0)
    for t in np.linspace(0, 5, 11):
        p = line.sample(t).position
        d = end - g0[:3, 3]
        off = p - g0[:3, 3] - ((p - g0[:3, 3]) @ d) / (d @ d) * d
        assert np.linalg.norm(off) < 1e-12  # on the straight line
        np.testing.assert_allclose(line.sample(t).rotation, g0[:3, :3], atol=1e-15)
    _check_derivatives(line, _times(5.0, (2.5,)))


def test_line_interpolated_orientation():
    g0 = _start()
    R1 = g0[:3, :3] @ so3_exp(np.array([0.0, 0.6, -0.4]))
    line = Line(g0, g0[:3, 3] + [0.1, 0.0, 0.0], duration=3.0, profile="quintic", end_rotation=R1)
    np.testing.assert_allclose(line.sample(3.0).rotation, R1, atol=1e-12)
    _check_derivatives(line, _times(3.0))


def test_circle_radius_plane_and_closure():
    g0 = _start()
    c = Circle(g0, radius=0.1, duration=10.0)
    for t in np.linspace(0, 10, 41):
        p = c.sample(t).position
        assert np.linalg.norm(p - c.center) == pytest.approx(0.1, abs=1e-12)
        assert p[2] == pytest.approx(g0[2, 3], abs=1e-12)  # horizontal: normal = base z
    np.testing.assert_allclose(c.sample(10.0).position, g0[:3, 3], atol=1e-12)
    np.testing.assert_allclose(c.sample(5.0).position, c.center - 0.1 * c.u, atol=1e-12)  # half-way: opposite point
    _check_derivatives(c, _times(10.0, (5.0,)))


@pytest.mark.parametrize("sides", [3, 4])
def test_regular_polygon_vertices_and_edges(sides):
    g0 = _start()
    poly = regular_polygon(g0, sides, 0.2, duration=10.0)
    V = poly.vertices
    assert len(V) == sides
    np.testing.assert_allclose(V[0], g0[:3, 3], atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(np.roll(V, -1, axis=0) - V, axis=1), 0.2, atol=1e-12)
    for k, t in enumerate(poly.times[:-1]):
        s = poly.sample(t)
        np.testing.assert_allclose(s.position, V[k], atol=1e-12)
        np.testing.assert_allclose(s.twist, 0.0, atol=1e-12)  # stops at every corner
    np.testing.assert_allclose(poly.sample(10.0).position, V[0], atol=1e-12)
    jumps = tuple(poly.times) + tuple((poly.times[:-1] + poly.times[1:]) / 2)
    _check_derivatives(poly, _times(10.0, jumps))


def test_waypoints_pass_through_poses_with_varying_orientation():
    g0 = _start()
    poses = []
    for off, rv in [((0, 0, 0), (0, 0, 0)), ((0.08, 0.1, 0.05), (0.3, 0, 0.1)), ((0.15, -0.02, 0.1), (0, -0.3, 0.2)),
                    ((0.0, 0.0, 0.0), (0, 0, 0))]:
        g = np.eye(4)
        g[:3, :3] = g0[:3, :3] @ so3_exp(np.array(rv, dtype=float))
        g[:3, 3] = g0[:3, 3] + off
        poses.append(g)
    wp = Waypoints(poses, duration=9.0)
    for g, t in zip(poses, np.linspace(0, 9, 4)):
        np.testing.assert_allclose(wp.sample(t).pose, g, atol=1e-12)
    np.testing.assert_allclose(wp.sample(0.0).twist, 0.0)
    np.testing.assert_allclose(wp.sample(9.0).twist, 0.0)
    _check_derivatives(wp, _times(9.0, (3.0, 6.0)))
    # C2 at the interior waypoints: acceleration continuous.
    for t in (3.0, 6.0):
        np.testing.assert_allclose(wp.sample(t - 1e-7).accel, wp.sample(t + 1e-7).accel, atol=1e-4)


def test_quintic_joint():
    q0, q1 = np.array([0.0, 1.0, -0.5]), np.array([0.5, 0.2, 0.3])
    tr = Quintic(q0, q1, 2.0)
    for t, q in ((0.0, q0), (2.0, q1)):
        s = tr.sample(t)
        np.testing.assert_allclose(s.q, q)
        np.testing.assert_allclose(s.qd, 0.0)
        np.testing.assert_allclose(s.qdd, 0.0, atol=1e-12)
    for t in _times(2.0):
        s, sp, sm = tr.sample(t), tr.sample(t + H), tr.sample(t - H)
        np.testing.assert_allclose(s.qd, (sp.q - sm.q) / (2 * H), atol=1e-8)
        np.testing.assert_allclose(s.qdd, (sp.qd - sm.qd) / (2 * H), atol=1e-6)


def test_trapezoidal_from_limits_respects_them_and_is_shortest():
    q0, q1 = np.zeros(3), np.array([1.0, -0.5, 0.2])
    vmax, amax = np.array([0.5, 0.5, 0.5]), np.array([1.0, 1.0, 1.0])
    tr = Trapezoidal(q0, q1, velocity_limit=vmax, acceleration_limit=amax)
    # Joint 1 limits: cruise 0.5 rad/s after 0.5 s of 1 rad/s^2: T = 1/0.5 + 0.5/1 = 2.5 s.
    assert tr.duration == pytest.approx(2.5)
    ts = np.linspace(0, tr.duration, 501)
    qd = np.array([tr.sample(t).qd for t in ts])
    qdd = np.array([tr.sample(t).qdd for t in ts])
    assert np.all(np.abs(qd) <= vmax + 1e-12)
    assert np.all(np.abs(qdd) <= amax + 1e-12)
    assert np.abs(qd[:, 0]).max() == pytest.approx(0.5)
    np.testing.assert_allclose(tr.sample(tr.duration).q, q1)
    # Straight line in joint space: every joint at the same fraction of its move.
    s = tr.sample(1.0)
    np.testing.assert_allclose(s.q / q1, s.q[0] / q1[0])


def test_trapezoidal_short_move_is_triangular():
    tr = Trapezoidal([0.0], [0.1], velocity_limit=1.0, acceleration_limit=1.0)
    assert tr.blend == pytest.approx(tr.duration / 2)
    assert tr.duration == pytest.approx(2 * math.sqrt(0.1))


def test_sampled_joint_trajectory_interpolates_and_rests():
    q = np.array([[0.0], [1.0], [2.0]])
    tr = SampledJointTrajectory(0.5, q, np.ones_like(q), np.zeros_like(q))
    assert tr.duration == 1.0
    assert tr.sample(0.25).q[0] == pytest.approx(0.5)
    assert tr.sample(0.5).q[0] == 1.0
    assert tr.sample(2.0).qd[0] == 0.0


@pytest.mark.parametrize("build, message", [
    (lambda: Line(np.eye(3), [0, 0, 0]), "4x4"),
    (lambda: Line(np.eye(4), [0, 0]), "end: expected shape (3,)"),
    (lambda: Line(np.eye(4), [0, 0, 1], duration=0.0), "duration"),
    (lambda: Line(np.eye(4), [0, 0, 1], profile="cubic"), "known: quintic, triangular"),
    (lambda: Circle(np.eye(4), radius=-0.1), "radius"),
    (lambda: Circle(np.eye(4), toward=(0, 0, 1)), "parallel"),
    (lambda: regular_polygon(np.eye(4), 2, 0.1), "sides"),
    (lambda: Polygon(np.zeros((3, 2)), np.eye(3)), "vertices"),
    (lambda: Polygon(np.zeros((2, 3)), np.eye(3)), "differ"),
    (lambda: Waypoints([np.eye(4)]), "at least 2"),
    (lambda: Waypoints([np.eye(4), np.eye(4)], duration=2.0, times=[0, 3]), "times"),
    (lambda: Quintic([0, 0], [1, 1, 1], 1.0), "q1"),
    (lambda: Trapezoidal([0], [1]), "give duration"),
])
def test_bad_input_is_rejected_with_a_message(build, message):
    with pytest.raises(TrajectoryError, match=message.replace("(", r"\(").replace(")", r"\)")):
        build()
