"""The PUMA 560 at published poses against published values.

Values: tests/data/golden/puma560_published.yaml, copied from the unit tests of P. Corke's
Robotics Toolbox (robotics-toolbox-python tests/test_DHRobot.py @ dff37c95, test_inertia and
test_gravload; robotics-toolbox-matlab unit_test/SerialLinkTest.m @ 38f19609, inertia_test and
gravload_test), for the Corke & Armstrong-Helouvry consensus parameter set. The toolbox's M
includes the link-side motor armature Jm G^2 on the diagonal, so we compare M + diag(armature).
Tolerance: half a unit in the last printed digit (4 decimals).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from conftest import DATA

GOLDEN = yaml.safe_load((DATA / "golden" / "puma560_published.yaml").read_text())


@pytest.mark.parametrize("case", GOLDEN["cases"], ids=[c["name"] for c in GOLDEN["cases"]])
def test_puma560_published_pose(case, models):
    robot = models("puma560")
    q = np.array(case["q"], dtype=float)
    atol = float(GOLDEN["atol"])
    assert GOLDEN["includes_armature"]
    M = robot.M(q) + np.diag(robot.armature)
    np.testing.assert_allclose(M, np.array(case["M"]), rtol=0, atol=atol)
    np.testing.assert_allclose(robot.G(q), np.array(case["G"]), rtol=0, atol=atol)
    # Without friction at rest, inverse dynamics with qdd = e_j gives column j of M plus G.
    for j in range(6):
        tau = robot.inverse_dynamics(q, np.zeros(6), np.eye(6)[j])
        np.testing.assert_allclose(tau - robot.G(q), np.array(case["M"])[:, j], rtol=0, atol=atol)
