"""Time scalings s(t) from 0 to 1 over a duration T, with their first two time derivatives.

Each profile is rest-to-rest: s(0) = 0, s(T) = 1, sdot(0) = sdot(T) = 0, and the functions
clamp outside [0, T] (s = 0 before, 1 after, derivatives 0).
"""

from __future__ import annotations

from collections.abc import Callable

from .base import TrajectoryError

__all__ = ["triangular", "quintic", "PROFILES", "get_profile", "Profile"]

Profile = Callable[[float, float], tuple[float, float, float]]


def triangular(t: float, T: float) -> tuple[float, float, float]:
    """Triangular velocity: constant acceleration 4/T^2 to T/2, then the same deceleration.

    The profile of the EECS 106 lab trajectories; the acceleration jumps at 0, T/2 and T.
    Returns (s, sdot [1/s], sddot [1/s^2]).
    """
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t >= T:
        return 1.0, 0.0, 0.0
    a = 4.0 / (T * T)
    if t < 0.5 * T:
        return 0.5 * a * t * t, a * t, a
    r = T - t
    return 1.0 - 0.5 * a * r * r, a * r, -a


def quintic(t: float, T: float) -> tuple[float, float, float]:
    """Minimum-jerk quintic 10 u^3 - 15 u^4 + 6 u^5 with u = t/T; zero acceleration at the ends."""
    if t <= 0.0:
        return 0.0, 0.0, 0.0
    if t >= T:
        return 1.0, 0.0, 0.0
    u = t / T
    u2 = u * u
    s = u2 * u * (10.0 - 15.0 * u + 6.0 * u2)
    sd = 30.0 * u2 * (1.0 - u) ** 2 / T
    sdd = 60.0 * u * (1.0 - 3.0 * u + 2.0 * u2) / (T * T)
    return s, sd, sdd


PROFILES: dict[str, Profile] = {"triangular": triangular, "quintic": quintic}


def get_profile(name: str) -> Profile:
    """The profile called ``name``; an unknown name fails with the list of known ones."""
    try:
        return PROFILES[name]
    except KeyError:
        raise TrajectoryError(f"unknown time profile {name!r}; known: {', '.join(sorted(PROFILES))}") from None
