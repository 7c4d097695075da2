"""The joint torque law: what a joint adds to the rigid-body torque. Defined once, here.

    tau = tau_rigid(q, qd, qdd) + armature * qdd + viscous * qd + coulomb * sign(qd)

tau_rigid = M(q) qdd + C(q, qd) qd + G(q) is the Lagrangian part the derivation produces; the
three joint terms are per joint (elementwise): armature, the reflected motor inertia
[kg m^2 or kg], adds diag(armature) to M; viscous [N m s/rad or N s/m] and Coulomb [N m or N]
friction oppose the joint velocity.

The functions take the backend's ``sign`` (numpy.sign, casadi.sign, sympy.sign), so the same
definition serves the CasADi translator (emitted inverse and forward dynamics), the check's
numeric twin and the controllers' model-based feedforward. This module imports nothing heavy:
the runtime model and the controllers use it without SymPy or CasADi.
"""

from __future__ import annotations

from typing import Any, Callable


def friction(qd: Any, viscous: Any, coulomb: Any, sign: Callable[[Any], Any],
             direction: Any = None) -> Any:
    """viscous * qd + coulomb * sign(direction) [N m], direction defaulting to qd.

    direction: the velocity whose sign the Coulomb term follows. Controllers pass the desired
    joint velocity (the measured one flips sign inside a control period near rest).
    """
    return viscous * qd + coulomb * sign(qd if direction is None else direction)


def joint_torque(qdd: Any, qd: Any, armature: Any, viscous: Any, coulomb: Any,
                 sign: Callable[[Any], Any], direction: Any = None) -> Any:
    """armature * qdd + viscous * qd + coulomb * sign(direction): the joint terms of tau."""
    return armature * qdd + friction(qd, viscous, coulomb, sign, direction)


def inverse_dynamics(rigid: Any, qdd: Any, qd: Any, armature: Any, viscous: Any, coulomb: Any,
                     sign: Callable[[Any], Any]) -> Any:
    """tau = rigid + joint terms, with rigid = M qdd + C qd + G [N m]."""
    return rigid + joint_torque(qdd, qd, armature, viscous, coulomb, sign)


def forward_dynamics_rhs(tau: Any, bias: Any, qd: Any, viscous: Any, coulomb: Any,
                         sign: Callable[[Any], Any]) -> Any:
    """The right-hand side b of (M + diag(armature)) qdd = b: tau - (C qd + G) - friction."""
    return tau - bias - friction(qd, viscous, coulomb, sign)
