"""SO(3)/SE(3) utilities and the damped pseudo-inverse (no robot model needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from controllers.linalg import damped_gram_inverse, damped_pinv, damped_solve
from controllers.se3 import (adjoint, body_to_tip_world, error_twist, hat, pose_error, se3_exp, se3_inverse, se3_log,
                             so3_exp, so3_log, so3_right_jacobian, spatial_to_tip_world, tip_world_to_spatial)

RNG = np.random.default_rng(7)


def _random_rotvec(angle: float) -> np.ndarray:
    a = RNG.normal(size=3)
    return angle * a / np.linalg.norm(a)


def _random_pose() -> np.ndarray:
    return se3_exp(np.concatenate((RNG.normal(size=3), _random_rotvec(RNG.uniform(0, 3.0)))))


def _mat_exp(A: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring of a Taylor series (independent of Rodrigues)."""
    k = max(0, int(math.ceil(math.log2(max(np.abs(A).max(), 1e-300)))) + 4)
    B = A / 2 ** k
    E, term = np.eye(len(A)), np.eye(len(A))
    for i in range(1, 20):
        term = term @ B / i
        E = E + term
    for _ in range(k):
        E = E @ E
    return E


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 0.3, 1.5, 3.0, math.pi - 1e-6, math.pi])
def test_so3_exp_log_round_trip(angle):
    for _ in range(5):
        w = _random_rotvec(angle)
        R = so3_exp(w)
        np.testing.assert_allclose(R, _mat_exp(hat(w)), atol=1e-12)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        w2 = so3_log(R)
        if angle < math.pi - 1e-3:
            np.testing.assert_allclose(w2, w, atol=1e-9)
        np.testing.assert_allclose(so3_exp(w2), R, atol=1e-9)  # at pi, w and -w are both valid


def test_se3_exp_log_round_trip_and_series():
    for angle in (0.0, 1e-8, 0.7, 2.9):
        xi = np.concatenate((RNG.normal(size=3), _random_rotvec(angle)))
        g = se3_exp(xi)
        W = np.zeros((4, 4))
        W[:3, :3], W[:3, 3] = hat(xi[3:]), xi[:3]
        np.testing.assert_allclose(g, _mat_exp(W), atol=1e-11)
        np.testing.assert_allclose(se3_log(g), xi, atol=1e-9)


def test_right_jacobian_against_finite_differences():
    w, wd, h = np.array([0.4, -0.9, 0.3]), np.array([0.2, 0.5, -0.7]), 1e-6
    R = so3_exp(w)
    Rdot = (so3_exp(w + h * wd) - so3_exp(w - h * wd)) / (2 * h)
    body = R.T @ Rdot  # = [Jr(w) wd]x
    np.testing.assert_allclose(0.5 * np.array([body[2, 1] - body[1, 2], body[0, 2] - body[2, 0], body[1, 0] - body[0, 1]]),
                               so3_right_jacobian(w) @ wd, atol=1e-8)


def test_adjoint_maps_body_to_spatial_twists():
    g, xi = _random_pose(), RNG.normal(size=6)
    W = np.zeros((4, 4))
    W[:3, :3], W[:3, 3] = hat(xi[3:]), xi[:3]
    Ws = g @ W @ se3_inverse(g)  # the spatial twist of the same motion
    np.testing.assert_allclose(adjoint(g) @ xi, np.concatenate((Ws[:3, 3], [Ws[2, 1], Ws[0, 2], Ws[1, 0]])), atol=1e-12)
    np.testing.assert_allclose(se3_inverse(g) @ g, np.eye(4), atol=1e-12)


def test_twist_frames_agree():
    """Body, spatial and tip-world twists describe one motion: pdot = v_s + w x p = R v_b."""
    g, xi_b = _random_pose(), RNG.normal(size=6)
    xi_s = adjoint(g) @ xi_b
    tip = body_to_tip_world(g, xi_b)
    np.testing.assert_allclose(spatial_to_tip_world(g[:3, 3], xi_s), tip, atol=1e-12)
    np.testing.assert_allclose(tip_world_to_spatial(g[:3, 3], tip), xi_s, atol=1e-12)
    # pdot by finite differences of g exp(t xi_b^):
    h = 1e-6
    pdot = (( g @ se3_exp(h * xi_b))[:3, 3] - (g @ se3_exp(-h * xi_b))[:3, 3]) / (2 * h)
    np.testing.assert_allclose(tip[:3], pdot, atol=1e-8)


def test_error_twist_is_the_body_log_in_tip_world_form():
    for _ in range(10):
        g, gd = _random_pose(), _random_pose()
        expected = body_to_tip_world(g, se3_log(se3_inverse(g) @ gd))
        np.testing.assert_allclose(error_twist(g, gd), expected, atol=1e-9)


def test_pure_rotation_error_gives_no_translation():
    """The conversion the workspace controller relies on: with p_d = p only w is non-zero,
    while the MLS spatial form of the same error has a linear part p x w."""
    g = _random_pose()
    gd = g.copy()
    gd[:3, :3] = so3_exp(np.array([0.2, -0.1, 0.3])) @ g[:3, :3]
    xi = error_twist(g, gd)
    np.testing.assert_allclose(xi[:3], 0.0, atol=1e-14)
    np.testing.assert_allclose(xi[3:], [0.2, -0.1, 0.3], atol=1e-12)
    xi_s = adjoint(g) @ se3_log(se3_inverse(g) @ gd)
    np.testing.assert_allclose(xi_s[:3], np.cross(g[:3, 3], xi_s[3:]), atol=1e-12)
    assert np.linalg.norm(xi_s[:3]) > 0.01


def test_pose_error_matches_its_definition():
    for angle in (0.0, 1e-7, 1.0, math.pi - 1e-5):
        g = _random_pose()
        gd = g.copy()
        gd[:3, :3] = so3_exp(_random_rotvec(angle)) @ g[:3, :3]
        gd[:3, 3] += [0.1, -0.2, 0.3]
        e = pose_error(gd, g)
        np.testing.assert_allclose(e[:3], [0.1, -0.2, 0.3], atol=1e-12)
        np.testing.assert_allclose(e[3:], so3_log(gd[:3, :3] @ g[:3, :3].T), atol=1e-9)


def test_damped_pinv_is_exact_when_well_conditioned():
    J = RNG.normal(size=(6, 7))
    np.testing.assert_allclose(damped_pinv(J), np.linalg.pinv(J), atol=1e-10)
    b = RNG.normal(size=6)
    np.testing.assert_allclose(J @ damped_solve(J, b), b, atol=1e-10)


def test_damped_pinv_stays_bounded_at_a_singularity():
    J = RNG.normal(size=(6, 7))
    U, s, Vt = np.linalg.svd(J, full_matrices=False)
    eps, lam = 0.05, 0.05
    for smallest in (1e-2, 1e-6, 0.0):
        s2 = s.copy()
        s2[-1] = smallest
        Js = U @ np.diag(s2) @ Vt
        P = damped_pinv(Js, eps, lam)
        assert np.all(np.isfinite(P))
        # ||J^+|| <= max(1/epsilon, 1/(2 lambda)) = 20
        assert np.linalg.norm(P, 2) <= max(1 / eps, 1 / (2 * lam)) + 1e-9
        np.testing.assert_allclose(damped_gram_inverse(Js, eps, lam), np.linalg.inv(Js @ Js.T + (lam ** 2) * (1 - smallest ** 2 / eps ** 2) * np.eye(6)), rtol=1e-9)
