"""A description's ``snap_angles:`` key: fixed rotations near quarter turns made exact, on request.

Sawyer's URDF writes quarter turns as 1.57079632679 (4.9e-12 rad short of pi/2). Asked to snap
them, the build must have fewer operations and agree, to rounding, with Pinocchio on the URDF
whose chain rotations were snapped independently (tests/oracle.py edits the URDF text); it must
differ from the unsnapped build by about what was snapped, and say what it changed. Without the
key nothing changes; bad values name the file and the field.
"""

from __future__ import annotations

import numpy as np
import pytest

import generator
from generator.errors import DescriptionError
from generator.locate import robots_dir
from oracle import oracle_from_file

ROBOTS = robots_dir()



def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(float(np.max(np.abs(b))), 1e-300))


@pytest.fixture(scope="module")
def snapped_sawyer(tmp_path_factory):
    folder = tmp_path_factory.mktemp("snap")
    path = folder / "sawyer_snapped.yaml"
    path.write_text(f"name: sawyer_snapped\nurdf: {ROBOTS / 'sawyer' / 'sawyer.urdf'}\n"
                    "base: base\ntip: right_hand\ngravity: [0.0, 0.0, -9.81]\nsnap_angles: 1.0e-9\n")
    return path, generator.load(path, out=folder / "build", verbose=False)


def test_snapped_sawyer_matches_pinocchio_on_the_snapped_urdf(snapped_sawyer):
    """Snapping moves sawyer's results by 1e-11 to 4e-11 relative, below the 1e-10 the other
    comparisons with Pinocchio allow; so the build must agree with the snapped model to 1e-12
    and differ from the unsnapped one by more, or the test could not tell them apart."""
    path, robot = snapped_sawyer
    snapped, raw = oracle_from_file(path), oracle_from_file(ROBOTS / "sawyer.yaml")
    rng = np.random.default_rng(11)
    to_snapped, to_raw = 0.0, 0.0
    for _ in range(50):
        q, qd, qdd = (rng.uniform(-2.5, 2.5, robot.n) for _ in range(3))
        for oracle, worst in ((snapped, "snapped"), (raw, "raw")):
            d = max(_relative(robot.M(q), oracle.M(q)), _relative(robot.G(q), oracle.G(q)),
                    _relative(robot.C(q, qd), oracle.C(q, qd)), _relative(robot.J(q), oracle.J(q)),
                    _relative(robot.Jdot(q, qd), oracle.Jdot(q, qd)),
                    _relative(robot.inverse_dynamics(q, qd, qdd), oracle.rnea(q, qd, qdd)))
            if worst == "snapped":
                to_snapped = max(to_snapped, d)
            else:
                to_raw = max(to_raw, d)
    assert to_snapped < 1e-12
    assert to_raw > 5e-12


def test_snapping_changes_the_model_by_what_was_snapped(snapped_sawyer, models):
    _, robot = snapped_sawyer
    raw = models("sawyer")
    rng = np.random.default_rng(12)
    diffs = [_relative(robot.G(q), raw.G(q)) for q in rng.uniform(-2.5, 2.5, (50, raw.n))]
    assert 1e-13 < max(diffs) < 1e-9          # 4.9e-12 rad per rotation, six rotations
    note = robot.manifest.info["snap_angles"]
    assert "right_j1" in note and "right_j6" in note and "4.9e-12 rad" in note


def test_snapping_saves_operations(snapped_sawyer, models):
    _, robot = snapped_sawyer
    ours, raw = robot.operations(), models("sawyer").operations()
    for name in ("M", "C", "G", "J", "Jdot", "inverse_dynamics", "forward_dynamics"):
        assert ours[name] < raw[name], name
    assert ours["M"] < 0.8 * raw["M"]


def test_dh_table_snapped_against_its_oracle(tmp_path):
    text = ("name: snapped_dh\nconvention: standard\nsnap_angles: 1.0e-4\njoints:\n"
            + "".join(f"  - {{a: {a}, alpha: {alpha}, d: {d}, inertial: {{mass: {m}, com: [0.01, 0.02, -0.03],"
                      f" inertia: {{ixx: 0.02, iyy: 0.03, izz: 0.025}}}}}}\n"
                      for a, alpha, d, m in [(0.0, 1.5708, 0.3, 2.0), (0.4, 0.0, 0.0, 1.5),
                                             (0.0, -1.5708, 0.1, 1.0), (0.0, 1.5708, 0.35, 0.8)]))
    path = tmp_path / "snapped_dh.yaml"
    path.write_text(text)
    robot = generator.load(path, out=tmp_path / "build", verbose=False)
    unsnapped = tmp_path / "raw_dh.yaml"
    unsnapped.write_text(text.replace("name: snapped_dh", "name: raw_dh").replace("snap_angles: 1.0e-4\n", ""))
    raw = generator.load(unsnapped, out=tmp_path / "build", verbose=False)
    assert robot.operations()["M"] < raw.operations()["M"]
    oracle = oracle_from_file(path)
    rng = np.random.default_rng(13)
    for _ in range(20):
        q, qd = rng.uniform(-2, 2, 4), rng.uniform(-2, 2, 4)
        assert _relative(robot.M(q), oracle.M(q)) < 1e-10
        assert _relative(robot.C(q, qd), oracle.C(q, qd)) < 1e-10
        assert _relative(robot.G(q), oracle.G(q)) < 1e-10
    assert _relative(raw.G(q), robot.G(q)) > 1e-8     # 3.7e-6 rad was snapped


def test_without_angles_to_snap_it_says_so(tmp_path):
    path = tmp_path / "plain.yaml"
    path.write_text("name: plain\nconvention: standard\nsnap_angles: 1.0e-9\njoints:\n"
                    "  - {a: 0.5, alpha: 0.0, d: 0.0, inertial: {mass: 1.0, com: [0.2, 0, 0],"
                    " inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}}}\n")
    chain = generator.read(path)
    assert dict(chain.info)["snap_angles"].endswith("none found")
    # the tolerance is part of the chain, so a cached build is not reused with another note
    plain = tmp_path / "plain_without.yaml"
    plain.write_text(path.read_text().replace("snap_angles: 1.0e-9\n", ""))
    assert generator.read(plain).content_hash() != chain.content_hash()


@pytest.mark.parametrize("value, message", [(-1e-9, ">= 0"), (0.01, "0.001"), ("'x'", "number"),
                                            ("true", "number")])
def test_bad_values_name_the_field(tmp_path, value, message):
    path = tmp_path / "bad.yaml"
    path.write_text(f"name: bad\nconvention: standard\nsnap_angles: {value}\njoints:\n"
                    "  - {a: 0.5, alpha: 0.0, d: 0.0, inertial: {mass: 1.0, com: [0.2, 0, 0],"
                    " inertia: {ixx: 0.01, iyy: 0.01, izz: 0.01}}}\n")
    with pytest.raises(DescriptionError) as info:
        generator.read(path)
    text = str(info.value)
    assert "snap_angles" in text and "bad.yaml" in text
    assert message in text, text
