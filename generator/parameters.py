"""Inertial parameters as data: the standard parameter vector of a chain, its names and units.

Per moving link i (1-based, after fixed joints are merged) the 10 parameters, in Pinocchio's
order (``Inertia.toDynamicParameters``)::

    m_i, mx_i, my_i, mz_i, Ixx_i, Ixy_i, Iyy_i, Ixz_i, Iyz_i, Izz_i

with (mx, my, mz) = m c the first mass moment and I the inertia tensor about the ORIGIN of link
frame i, all in link-frame-i axes (link frame i as defined in description.py: the frame that
joint i moves). The vector stacks links from base to tip (10 n entries). With joint parameters
(``joints=True``) three entries per joint follow, joint by joint::

    Ia_i, fv_i, fc_i      armature, viscous and Coulomb friction of joint i

so that the full inverse dynamics of joint_law.py is linear in all 13 n numbers. In these
coordinates every dynamic quantity (M, C, G, tau) is linear in the parameters: this is what the
regressor (regressor.py) and identification (identify.py) rest on.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .description import Chain, Inertial, check_inertial
from .errors import GeneratorError

LINK_PARAMETERS = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Iyy", "Ixz", "Iyz", "Izz")
JOINT_PARAMETERS = ("Ia", "fv", "fc")
_LINK_UNITS = ("kg", "kg m", "kg m", "kg m") + ("kg m^2",) * 6
_JOINT_UNITS = {"revolute": ("kg m^2", "N m s/rad", "N m"), "prismatic": ("kg", "N s/m", "N")}


class ParameterError(GeneratorError, ValueError):
    """A parameter vector of the wrong size, or one that no rigid body has."""


def link_parameters(inertial: Inertial) -> np.ndarray:
    """The 10 standard parameters of one link (module docstring order), shape (10,).

    inertial: mass [kg], com in the link frame [m], inertia about the com [kg m^2].
    """
    m = inertial.mass
    c = np.array(inertial.com, dtype=float)
    I = inertial.tensor() + m * (c @ c * np.eye(3) - np.outer(c, c))   # about the link origin
    return np.array([m, *(m * c), I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def inertial_from_parameters(p: np.ndarray) -> Inertial:
    """The inverse of :func:`link_parameters`; a massless link must have zero first moment."""
    p = np.asarray(p, dtype=float)
    m, h = float(p[0]), p[1:4]
    Io = np.array([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
    if m == 0.0:
        if np.any(h != 0.0):
            raise ParameterError(f"zero mass with a non-zero first moment {h.tolist()}: "
                                 "no body has it")
        c = np.zeros(3)
    else:
        c = h / m
    Ic = Io - m * (c @ c * np.eye(3) - np.outer(c, c))
    # Rounding noise of the subtraction (a point mass comes back as ~1e-18 entries) is removed.
    scale = max(float(np.abs(Io).max()), m * float(c @ c))
    Ic[np.abs(Ic) <= 1e-13 * scale] = 0.0
    return Inertial(m, tuple(float(v) for v in c),  # type: ignore[arg-type]
                    (float(Ic[0, 0]), float(Ic[0, 1]), float(Ic[0, 2]), float(Ic[1, 1]),
                     float(Ic[1, 2]), float(Ic[2, 2])))


def parameter_names(chain: Chain, joints: bool = False) -> tuple[str, ...]:
    """Names of the standard parameters: ``m_1, mx_1, ..., Izz_n`` then ``Ia_1, fv_1, fc_1, ...``."""
    names = [f"{p}_{i + 1}" for i in range(chain.n) for p in LINK_PARAMETERS]
    if joints:
        names += [f"{p}_{i + 1}" for i in range(chain.n) for p in JOINT_PARAMETERS]
    return tuple(names)


def parameter_units(chain: Chain, joints: bool = False) -> tuple[str, ...]:
    """Units of the standard parameters, in the order of :func:`parameter_names`.

    A prismatic joint's link parameters keep their units; its joint parameters are [kg],
    [N s/m] and [N].
    """
    units = list(_LINK_UNITS) * chain.n
    if joints:
        for joint in chain.joints:
            units += _JOINT_UNITS[joint.kind]
    return tuple(units)


def standard_parameters(chain: Chain, joints: bool = False) -> np.ndarray:
    """The standard parameter vector of ``chain``: shape (10 n,), or (13 n,) with ``joints``."""
    parts = [link_parameters(link) for link in chain.links]
    if joints:
        parts += [np.array([j.armature, j.viscous, j.coulomb]) for j in chain.joints]
    return np.concatenate(parts)


def chain_with_parameters(chain: Chain, pi: np.ndarray, check: str | None = "semidefinite") -> Chain:
    """``chain`` with its link inertials (and joint parameters, given 13 n numbers) set from pi.

    pi: standard parameters, shape (10 n,) or (13 n,) (module docstring order).
    check: "strict" or "semidefinite" (description.check_inertial: mass >= 0, a realisable
    inertia about the com) for every link, or None for no physical check (identified
    parameters can be inconsistent).
    """
    pi = np.asarray(pi, dtype=float)
    n = chain.n
    if pi.ndim != 1 or pi.shape[0] not in (10 * n, 13 * n):
        raise ParameterError(f"{chain.name}: expected a parameter vector of shape ({10 * n},) or "
                             f"({13 * n},) for {n} joints, got shape {pi.shape}")
    if not np.all(np.isfinite(pi)):
        bad = [parameter_names(chain, True)[k] for k in np.flatnonzero(~np.isfinite(pi))]
        raise ParameterError(f"{chain.name}: parameters {bad[:5]} are not finite")
    links = []
    for i in range(n):
        try:
            inertial = inertial_from_parameters(pi[10 * i:10 * i + 10])
        except ParameterError as err:
            raise ParameterError(f"{chain.name}: link {i + 1}: {err}") from None
        if check is not None:
            try:
                check_inertial(inertial, chain.source, f"link {i + 1}", check)
            except GeneratorError as err:
                raise ParameterError(f"{chain.name}: parameters of link {i + 1} are not physically "
                                     f"consistent: {err}") from None
        links.append(inertial)
    joints = chain.joints
    if pi.shape[0] == 13 * n:
        jp = pi[10 * n:].reshape(n, 3)
        joints = tuple(replace(j, armature=float(a), viscous=float(v), coulomb=float(c))
                       for j, (a, v, c) in zip(chain.joints, jp))
    return replace(chain, links=tuple(links), joints=joints)
