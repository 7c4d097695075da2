"""Random serial chains for the property tests (hypothesis strategies), shared by the tests of
the modified DH frames (test_frames.py) and of J's scaled form (test_scaled.py): odd axes,
prismatic joints, origins and posts with rotations of every kind, a tool."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from generator.description import Chain, Inertial, Joint
from generator.transforms import xyz_rpy_steps

LENGTHS = st.one_of(st.just(0.0), st.floats(-0.5, 0.5))
AXES = st.one_of(st.sampled_from([(0.0, 0.0, 1.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)]),
                 st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.2, 1)))
UNIT_INERTIA = Inertial(1.0, (0.0, 0.0, 0.0), (0.02, 0.0, 0.0, 0.02, 0.0, 0.02))


def random_chains(max_joints: int, angles: tuple[float, ...], varied_inertia: bool) -> st.SearchStrategy:
    """Chains of 1 to ``max_joints`` joints whose rotation angles are drawn from ``angles`` or
    anywhere in [-pi, pi]; links of random positive definite inertias if ``varied_inertia``,
    else UNIT_INERTIA."""
    angle = st.one_of(st.sampled_from(angles), st.floats(-math.pi, math.pi))

    @st.composite
    def chain(draw) -> Chain:
        n = draw(st.integers(1, max_joints))
        joints, links = [], []
        for i in range(n):
            axis = np.array(draw(AXES), dtype=float)
            axis = tuple(float(v) for v in axis / np.linalg.norm(axis))
            origin = xyz_rpy_steps([draw(LENGTHS) for _ in range(3)], [draw(angle) for _ in range(3)])
            post = xyz_rpy_steps([draw(LENGTHS) for _ in range(3)], [draw(angle) for _ in range(3)])
            kind = draw(st.sampled_from(["revolute", "revolute", "prismatic"]))
            joints.append(Joint(f"j{i}", kind, origin, axis, post))
            if varied_inertia:
                d = [draw(st.floats(0.01, 0.2)) for _ in range(3)]
                links.append(Inertial(draw(st.floats(0.1, 5.0)), tuple(draw(LENGTHS) for _ in range(3)),
                                      (d[0] + d[1], 0.001, -0.002, d[1] + d[2], 0.003, d[0] + d[2])))
            else:
                links.append(UNIT_INERTIA)
        tool = xyz_rpy_steps([draw(LENGTHS) for _ in range(3)], [draw(angle) for _ in range(3)])
        return Chain("random", "urdf", tuple(joints), tuple(links), tool)

    return chain()
