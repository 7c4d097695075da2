"""Tests of the Pinocchio oracle itself (tests/oracle.py).

Nothing here touches the generator under test: the oracle is checked against
textbook closed forms, plain-NumPy DH products, finite differences, energies
computed directly from the DH tables, and the raw URDF XML.
"""
from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
import oracle as orc  # noqa: E402
from oracle import oracle_from_file  # noqa: E402

REF = Path("/work/shared/reference/robots")
PANDA_URDF = REF / "panda" / "panda.urdf"
BAXTER_URDF = REF / "baxter" / "baxter.urdf"
SAWYER_URDF = REF / "sawyer" / "sawyer.urdf"
ROBOTS_DIR = Path(__file__).resolve().parent.parent / "robots"

RNG = np.random.default_rng(20240613)


def write_yaml(tmp_path, name, desc) -> Path:
    p = tmp_path / f"{name}.yaml"
    p.write_text(yaml.safe_dump(desc, sort_keys=False))
    return p


# ----------------------------------------------------------------- plain numpy DH
def dh_std(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])


def dh_mod(theta, d, a, alpha):
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[ct, -st, 0.0, a],
                     [st * ca, ct * ca, -sa, -sa * d],
                     [st * sa, ct * sa, ca, ca * d],
                     [0.0, 0.0, 0.0, 1.0]])


def xyz_rpy(spec):
    T = np.eye(4)
    if spec:
        r, p, y = spec.get("rpy", [0, 0, 0])
        Rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
        Ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
        Rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
        T[:3, :3] = Rz @ Ry @ Rx
        T[:3, 3] = spec.get("xyz", [0, 0, 0])
    return T


def numpy_link_frames(desc, q):
    """[T_base_frame1, ..., T_base_framen], T_base_tip from the DH table in plain numpy."""
    f = dh_std if desc["convention"] == "standard" else dh_mod
    T = xyz_rpy(desc.get("base"))
    frames = []
    for qi, row in zip(q, desc["joints"]):
        off = row.get("offset", 0.0)
        if row.get("type", "revolute") == "revolute":
            theta, d = qi + off, row.get("d", 0.0)
        else:
            theta, d = row.get("theta", 0.0), qi + off
        T = T @ f(theta, d, row.get("a", 0.0), row.get("alpha", 0.0))
        frames.append(T)
    return frames, T @ xyz_rpy(desc.get("tool"))


def vee(S):
    return np.array([S[2, 1] - S[1, 2], S[0, 2] - S[2, 0], S[1, 0] - S[0, 1]]) / 2.0


def random_inertial(rng):
    A = rng.normal(size=(3, 3))
    I = A @ A.T * 0.05 + 0.01 * np.eye(3)
    return {"mass": float(rng.uniform(0.5, 3.0)),
            "com": [float(x) for x in rng.uniform(-0.15, 0.15, 3)],
            "inertia": {"ixx": float(I[0, 0]), "iyy": float(I[1, 1]), "izz": float(I[2, 2]),
                        "ixy": float(I[0, 1]), "ixz": float(I[0, 2]), "iyz": float(I[1, 2])}}


def spatial_arm(convention, rng=None):
    """A 5-dof arm with a prismatic joint, offsets, base and tool, general inertias."""
    rng = rng or np.random.default_rng(7)
    rows = [
        {"name": "j1", "a": 0.05, "alpha": np.pi / 2, "d": 0.3, "offset": 0.2},
        {"name": "j2", "a": 0.4, "alpha": 0.1, "d": 0.02, "offset": -0.4},
        {"name": "j3", "type": "prismatic", "a": 0.03, "alpha": -np.pi / 2, "theta": 0.3,
         "offset": 0.1},
        {"name": "j4", "a": 0.0, "alpha": np.pi / 2, "d": 0.25},
        {"name": "j5", "a": 0.1, "alpha": -0.7, "d": 0.05, "offset": 1.0},
    ]
    for r in rows:
        r["alpha"] = float(r["alpha"])
        r["inertial"] = random_inertial(rng)
    rows[3].pop("inertial")                       # one massless link
    rows[1]["inertial"]["inertia"].pop("ixy")     # a missing inertia key
    return {"name": f"arm_{convention}", "convention": convention,
            "gravity": [0.3, -1.0, -9.5],
            "base": {"xyz": [0.1, -0.2, 0.5], "rpy": [0.2, -0.3, 0.9]},
            "tool": {"xyz": [0.0, 0.02, 0.1], "rpy": [0.5, 0.1, -0.4]},
            "joints": rows}


# ----------------------------------------------------------------- (1) planar closed form
P = dict(m1=1.3, m2=0.8, l1=0.7, l2=0.5, lc1=0.35, lc2=0.2, I1=0.06, I2=0.025, g=9.81)


def planar2_desc(convention):
    m1, m2, l1, l2, lc1, lc2, I1, I2 = (P[k] for k in ("m1", "m2", "l1", "l2", "lc1", "lc2", "I1", "I2"))
    if convention == "standard":   # frame i at the far end of link i
        rows = [{"a": l1, "alpha": 0.0, "d": 0.0,
                 "inertial": {"mass": m1, "com": [lc1 - l1, 0, 0], "inertia": {"izz": I1, "ixx": 0.01, "iyy": 0.07}}},
                {"a": l2, "alpha": 0.0, "d": 0.0,
                 "inertial": {"mass": m2, "com": [lc2 - l2, 0, 0], "inertia": {"izz": I2, "ixx": 0.002, "iyy": 0.03}}}]
    else:                          # frame i at joint i
        rows = [{"a": 0.0, "alpha": 0.0,
                 "inertial": {"mass": m1, "com": [lc1, 0, 0], "inertia": {"izz": I1, "ixx": 0.01, "iyy": 0.07}}},
                {"a": l1, "alpha": 0.0,
                 "inertial": {"mass": m2, "com": [lc2, 0, 0], "inertia": {"izz": I2, "ixx": 0.002, "iyy": 0.03}}}]
    return {"name": "planar2", "convention": convention, "gravity": [0.0, -P["g"], 0.0], "joints": rows}


def planar2_closed_form(q, qd):
    m1, m2, l1, lc1, lc2, I1, I2, g = (P[k] for k in ("m1", "m2", "l1", "lc1", "lc2", "I1", "I2", "g"))
    c1, c2, s2, c12 = np.cos(q[0]), np.cos(q[1]), np.sin(q[1]), np.cos(q[0] + q[1])
    M11 = m1 * lc1**2 + I1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I2
    M12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    M22 = m2 * lc2**2 + I2
    h = -m2 * l1 * lc2 * s2
    M = np.array([[M11, M12], [M12, M22]])
    C = np.array([[h * qd[1], h * (qd[0] + qd[1])], [-h * qd[0], 0.0]])
    G = np.array([(m1 * lc1 + m2 * l1) * g * c1 + m2 * lc2 * g * c12, m2 * lc2 * g * c12])
    return M, C, G


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_planar2_closed_form(tmp_path, convention):
    o = oracle_from_file(write_yaml(tmp_path, "planar2", planar2_desc(convention)))
    assert o.n == 2 and o.joint_names == ["q1", "q2"]
    for _ in range(10):
        q, qd, qdd = RNG.uniform(-np.pi, np.pi, 2), RNG.normal(size=2), RNG.normal(size=2)
        M, C, G = planar2_closed_form(q, qd)
        np.testing.assert_allclose(o.M(q), M, atol=1e-12)
        np.testing.assert_allclose(o.C(q, qd), C, atol=1e-12)
        np.testing.assert_allclose(o.G(q), G, atol=1e-12)
        np.testing.assert_allclose(o.rnea(q, qd, qdd), M @ qdd + C @ qd + G, atol=1e-11)


def test_default_gravity(tmp_path):
    """No gravity key: [0, 0, -9.81] in the base frame."""
    desc = planar2_desc("standard")
    desc.pop("gravity")
    o = oracle_from_file(write_yaml(tmp_path, "g", desc))
    np.testing.assert_allclose(o.model.gravity.linear, [0, 0, -9.81])
    for _ in range(3):   # arm moves in the horizontal plane: no gravity torque
        np.testing.assert_allclose(o.G(RNG.uniform(-3, 3, 2)), 0.0, atol=1e-12)
    # base roll of +90 deg: DH y0 points up (base +z), the closed form (g along -y0) applies
    desc["base"] = {"xyz": [0.3, 0.1, 0.2], "rpy": [float(np.pi / 2), 0.0, 0.0]}
    o = oracle_from_file(write_yaml(tmp_path, "g", desc))
    for _ in range(3):
        q, qd = RNG.uniform(-3, 3, 2), RNG.normal(size=2)
        M, C, G = planar2_closed_form(q, qd)
        np.testing.assert_allclose(o.G(q), G, atol=1e-12)
        np.testing.assert_allclose(o.M(q), M, atol=1e-12)


# ----------------------------------------------------------------- (2) fk vs numpy DH
@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_fk_matches_numpy_dh(tmp_path, convention):
    desc = spatial_arm(convention)
    o = oracle_from_file(write_yaml(tmp_path, "arm", desc))
    assert o.joint_names == ["j1", "j2", "j3", "j4", "j5"]
    for _ in range(10):
        q = RNG.uniform(-np.pi, np.pi, o.n)
        _, T = numpy_link_frames(desc, q)
        np.testing.assert_allclose(o.fk(q), T, atol=1e-12)


# ----------------------------------------------------------------- (3) J, Jdot vs FD
def fd_jacobian(o, q, h=1e-6):
    J = np.zeros((6, o.n))
    for i in range(o.n):
        e = np.zeros(o.n)
        e[i] = h
        Tp, Tm = o.fk(q + e), o.fk(q - e)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        dR = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h)
        J[3:, i] = vee(dR @ o.fk(q)[:3, :3].T)
    return J


def fd_jdot(o, q, qd, h=1e-6):
    return (o.J(q + h * qd) - o.J(q - h * qd)) / (2 * h)


def check_J_Jdot(o, trials=4):
    for _ in range(trials):
        q, qd = RNG.uniform(-2.0, 2.0, o.n), RNG.normal(size=o.n)
        np.testing.assert_allclose(o.J(q), fd_jacobian(o, q), atol=1e-8)
        np.testing.assert_allclose(o.Jdot(q, qd), fd_jdot(o, q, qd), atol=1e-7)


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_J_Jdot_fd_dh(tmp_path, convention):
    check_J_Jdot(oracle_from_file(write_yaml(tmp_path, "arm", spatial_arm(convention))))


def test_J_Jdot_fd_urdf_panda():
    check_J_Jdot(orc.urdf_oracle(PANDA_URDF, "panda_link0", "panda_link8"))


def test_J_Jdot_fd_urdf_baxter_base_not_root():
    check_J_Jdot(orc.urdf_oracle(BAXTER_URDF, "left_arm_mount", "left_gripper"))


# ----------------------------------------------------------------- dynamics from energies
def numpy_energies(desc, q, qd, h=1e-6):
    """Kinetic and potential energy straight from the DH table (numpy, FD velocities)."""
    g = np.asarray(desc.get("gravity", [0, 0, -9.81]), float)
    F0, _ = numpy_link_frames(desc, q)
    Fp, _ = numpy_link_frames(desc, q + h * qd)
    Fm, _ = numpy_link_frames(desc, q - h * qd)
    K = V = 0.0
    for row, T, Tp, Tm in zip(desc["joints"], F0, Fp, Fm):
        inr = row.get("inertial")
        if not inr:
            continue
        m, c = inr["mass"], np.append(inr.get("com", [0, 0, 0]), 1.0)
        I = inr.get("inertia", {})
        gI = lambda k: I.get(k, 0.0)  # noqa: E731
        Ic = np.array([[gI("ixx"), gI("ixy"), gI("ixz")], [gI("ixy"), gI("iyy"), gI("iyz")],
                       [gI("ixz"), gI("iyz"), gI("izz")]])
        v = ((Tp - Tm) @ c)[:3] / (2 * h)
        w = vee((Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T)
        R = T[:3, :3]
        K += 0.5 * m * v @ v + 0.5 * w @ R @ Ic @ R.T @ w
        V += -m * g @ (T @ c)[:3]
    return K, V


@pytest.mark.parametrize("convention", ["standard", "modified"])
def test_dh_energies(tmp_path, convention):
    """M against the kinetic energy, G against dV/dq, both computed from the table."""
    desc = spatial_arm(convention)
    o = oracle_from_file(write_yaml(tmp_path, "arm", desc))
    for _ in range(4):
        q, qd = RNG.uniform(-2, 2, o.n), RNG.normal(size=o.n)
        K, _ = numpy_energies(desc, q, qd)
        np.testing.assert_allclose(0.5 * qd @ o.M(q) @ qd, K, rtol=1e-8, atol=1e-10)
        Gfd = np.zeros(o.n)
        for i in range(o.n):
            e = np.zeros(o.n)
            e[i] = 1e-6
            Gfd[i] = (numpy_energies(desc, q + e, qd)[1] - numpy_energies(desc, q - e, qd)[1]) / 2e-6
        np.testing.assert_allclose(o.G(q), Gfd, atol=1e-7)
        # and a polarisation: M is fully determined by K on enough directions
        for _k in range(3):
            u = RNG.normal(size=o.n)
            np.testing.assert_allclose(0.5 * u @ o.M(q) @ u, numpy_energies(desc, q, u)[0],
                                       rtol=1e-8, atol=1e-10)


def christoffel_fd(o, q, qd, h=1e-6):
    n = o.n
    dM = np.zeros((n, n, n))   # dM[:, :, i] = dM/dq_i
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        dM[:, :, i] = (o.M(q + e) - o.M(q - e)) / (2 * h)
    C = np.zeros((n, n))
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(0.5 * (dM[k, j, i] + dM[k, i, j] - dM[i, j, k]) * qd[i] for i in range(n))
    return C


@pytest.mark.parametrize("which", ["dh_standard", "dh_modified", "panda", "baxter_mount"])
def test_C_is_christoffel_and_rnea_consistent(tmp_path, which):
    if which.startswith("dh_"):
        o = oracle_from_file(write_yaml(tmp_path, "arm", spatial_arm(which[3:])))
    elif which == "panda":
        o = orc.urdf_oracle(PANDA_URDF, "panda_link0", "panda_link8")
    else:
        o = orc.urdf_oracle(BAXTER_URDF, "left_arm_mount", "left_gripper")
    for _ in range(3):
        q, qd, qdd = RNG.uniform(-2, 2, o.n), RNG.normal(size=o.n), RNG.normal(size=o.n)
        M, C, G = o.M(q), o.C(q, qd), o.G(q)
        np.testing.assert_allclose(M, M.T, atol=0)
        assert np.linalg.eigvalsh(M).min() > 0
        np.testing.assert_allclose(C, christoffel_fd(o, q, qd), atol=1e-7)
        Mdot = (o.M(q + 1e-6 * qd) - o.M(q - 1e-6 * qd)) / 2e-6
        S = Mdot - 2 * C
        np.testing.assert_allclose(S, -S.T, atol=1e-7)
        np.testing.assert_allclose(o.rnea(q, qd, qdd), M @ qdd + C @ qd + G, atol=1e-9)
        np.testing.assert_allclose(o.rnea(q, np.zeros(o.n), np.zeros(o.n)), G, atol=1e-12)


# ----------------------------------------------------------------- (4) URDF merged masses
def urdf_subtree_mass(urdf, first_child_link):
    root = ET.parse(str(urdf)).getroot()
    mass = {}
    for l in root.findall("link"):
        i = l.find("inertial")
        mass[l.get("name")] = float(i.find("mass").get("value")) if i is not None else 0.0
    kids = {}
    for j in root.findall("joint"):
        kids.setdefault(j.find("parent").get("link"), []).append(j.find("child").get("link"))
    total, stack = 0.0, [first_child_link]
    while stack:
        l = stack.pop()
        total += mass[l]
        stack.extend(kids.get(l, []))
    return total


def first_joint_child(urdf, joint):
    root = ET.parse(str(urdf)).getroot()
    for j in root.findall("joint"):
        if j.get("name") == joint:
            return j.find("child").get("link")
    raise KeyError(joint)


@pytest.mark.parametrize("urdf,base,tip,first,n", [
    (PANDA_URDF, "panda_link0", "panda_link8", "panda_joint1", 7),
    (PANDA_URDF, "panda_link0", "panda_hand_tcp", "panda_joint1", 7),
    (BAXTER_URDF, "base", "left_gripper", "left_s0", 7),
    (BAXTER_URDF, "base", "right_gripper", "right_s0", 7),
    (BAXTER_URDF, "left_arm_mount", "left_gripper", "left_s0", 7),
    (SAWYER_URDF, "base", "right_hand", "right_j0", 7),
])
def test_urdf_merged_mass(urdf, base, tip, first, n):
    o = orc.urdf_oracle(urdf, base, tip)
    assert o.n == n and o.joint_names[0] == first
    expected = urdf_subtree_mass(urdf, first_joint_child(urdf, first))
    assert o.total_mass() == pytest.approx(expected, rel=1e-12)
    # and the mass really acts: the vertical force to hold the arm equals m g when the
    # tip-side bodies are stacked; cheaper proxy: potential-energy gradient check of G
    q = RNG.uniform(-1, 1, o.n)
    pe = lambda qq: orc.pin.computePotentialEnergy(o.model, o.data, o.q_pin(qq))  # noqa: E731
    Gfd = np.array([(pe(q + 1e-6 * e) - pe(q - 1e-6 * e)) / 2e-6 for e in np.eye(o.n)])
    np.testing.assert_allclose(o.G(q), Gfd, atol=1e-6)


def test_panda_hand_merged_into_link7():
    """Panda hand (0.73 kg) and fingers (2 x 0.015 kg) hang below joint 7 at zero opening."""
    o = orc.urdf_oracle(PANDA_URDF, "panda_link0", "panda_link8")
    assert o.model.inertias[7].mass == pytest.approx(0.735522 + 0.73 + 0.03, rel=1e-12)


# ----------------------------------------------------------------- base != URDF root
def test_base_not_root_baxter(tmp_path):
    g_world = np.array([0.0, 0.0, -9.81])
    full = orc.urdf_oracle(BAXTER_URDF, "base", "left_gripper")
    T_wb = np.array(full.model.frames[full.model.getFrameId("left_arm_mount", orc.pin.FrameType.BODY)]
                    .placement.homogeneous)   # constant (fixed joints only above it)
    R = T_wb[:3, :3]
    assert not np.allclose(R, np.eye(3))
    desc = {"name": "bl", "urdf": str(BAXTER_URDF), "base": "left_arm_mount", "tip": "left_gripper",
            "gravity": [float(x) for x in R.T @ g_world],
            "joints": {"left_s0": {"armature": 0.1, "friction": {"viscous": 1.0, "coulomb": 0.5}}}}
    mnt = oracle_from_file(write_yaml(tmp_path, "bl", desc))
    np.testing.assert_allclose(mnt.base_pose, T_wb, atol=1e-12)
    for _ in range(4):
        q, qd, qdd = RNG.uniform(-1.5, 1.5, 7), RNG.normal(size=7), RNG.normal(size=7)
        np.testing.assert_allclose(T_wb @ mnt.fk(q), full.fk(q), atol=1e-12)
        for A, B in ((mnt.J(q), full.J(q)), (mnt.Jdot(q, qd), full.Jdot(q, qd))):
            np.testing.assert_allclose(A[:3], R.T @ B[:3], atol=1e-12)
            np.testing.assert_allclose(A[3:], R.T @ B[3:], atol=1e-12)
        np.testing.assert_allclose(mnt.M(q), full.M(q), atol=1e-12)
        np.testing.assert_allclose(mnt.C(q, qd), full.C(q, qd), atol=1e-12)
        np.testing.assert_allclose(mnt.G(q), full.G(q), atol=1e-11)
        # armature/friction extras are ignored: pure rigid-body inverse dynamics
        np.testing.assert_allclose(mnt.rnea(q, qd, qdd), full.rnea(q, qd, qdd), atol=1e-10)


def test_base_not_root_moving_joints_above_are_locked(tmp_path):
    """panda_link2 as base: joints 1-2 are upstream, locked at zero, their links leave.

    panda_link2 is tilted (roll -pi/2) in the URDF root frame, so gravity given in the
    base frame must be rotated into Pinocchio's world, and J/Jdot rotated back.
    """
    full = orc.urdf_oracle(PANDA_URDF, "panda_link0", "panda_link8")
    R = orc.rpy_matrix([-np.pi / 2, 0, 0])      # panda_link2 in panda_link0 at q1 = q2 = 0
    g0 = np.array([0.0, 0.0, -9.81])
    desc = {"urdf": str(PANDA_URDF), "base": "panda_link2", "tip": "panda_link8",
            "gravity": [float(x) for x in R.T @ g0]}
    sub = oracle_from_file(write_yaml(tmp_path, "sub", desc))
    assert sub.joint_names == [f"panda_joint{i}" for i in range(3, 8)]
    T_02 = np.eye(4)
    T_02[:3, :3], T_02[:3, 3] = R, [0, 0, 0.333]
    np.testing.assert_allclose(sub.base_pose, T_02, atol=1e-12)
    np.testing.assert_allclose(sub.model.gravity.linear, g0, atol=1e-12)
    for _ in range(3):
        qs, qds = RNG.uniform(-1.5, 1.5, 5), RNG.normal(size=5)
        q, qd = np.concatenate([[0, 0], qs]), np.concatenate([[0, 0], qds])
        np.testing.assert_allclose(T_02 @ sub.fk(qs), full.fk(q), atol=1e-12)
        for A, B in ((sub.J(qs), full.J(q)), (sub.Jdot(qs, qds), full.Jdot(q, qd))):
            np.testing.assert_allclose(A[:3], R.T @ B[:3, 2:], atol=1e-12)
            np.testing.assert_allclose(A[3:], R.T @ B[3:, 2:], atol=1e-12)
        np.testing.assert_allclose(sub.M(qs), full.M(q)[2:, 2:], atol=1e-12)
        np.testing.assert_allclose(sub.C(qs, qds), full.C(q, qd)[2:, 2:], atol=1e-12)
        np.testing.assert_allclose(sub.G(qs), full.G(q)[2:], atol=1e-12)
    assert sub.total_mass() == pytest.approx(full.total_mass() - (4.970684 + 0.646926))  # links 1, 2


# ----------------------------------------------------------------- continuous joints, URDF vs DH
PLANAR_URDF = """<?xml version="1.0"?>
<robot name="planar">
  <link name="world_link"/>
  <link name="base_link"><inertial><mass value="5"/><origin xyz="0 0 0"/>
    <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="link1"><inertial><mass value="{m1}"/><origin xyz="{lc1} 0 0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.07" iyz="0" izz="{I1}"/></inertial></link>
  <link name="link2"><inertial><mass value="{m2}"/><origin xyz="{lc2} 0 0"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="{I2}"/></inertial></link>
  <link name="tool"/>
  <link name="sensor"><inertial><mass value="0.4"/><origin xyz="0 0.1 0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="fix" type="fixed"><parent link="world_link"/><child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <joint name="j1" type="{t1}"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="j2" type="{t2}"><parent link="link1"/><child link="link2"/>
    <origin xyz="{l1} 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <joint name="jt" type="fixed"><parent link="link2"/><child link="tool"/>
    <origin xyz="{l2} 0 0" rpy="0 0 0"/></joint>
  <joint name="js" type="continuous"><parent link="link1"/><child link="sensor"/>
    <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/></joint>
</robot>
"""


@pytest.mark.parametrize("t1,t2", [("revolute", "revolute"), ("continuous", "continuous"),
                                   ("continuous", "revolute")])
def test_urdf_continuous_planar_vs_dh(tmp_path, t1, t2):
    """URDF path and DH path agree; continuous joints take plain angles.

    The URDF hangs a 0.4 kg 'sensor' off link1 through an off-chain continuous joint
    (locked at angle 0, i.e. [cos, sin] = [1, 0]); the DH twin carries that mass in link 1.
    """
    urdf = tmp_path / "planar.urdf"
    urdf.write_text(PLANAR_URDF.format(t1=t1, t2=t2, **P))
    ou = orc.oracle_from_file(urdf, tip="tool")         # base defaults to the root
    assert ou.joint_names == ["j1", "j2"] and ou.n == 2
    assert ou.model.nq == 2 + (t1 == "continuous") + (t2 == "continuous")
    desc = planar2_desc("modified")
    # merge the sensor (0.4 kg at y=0.1 in link-1 frame, izz 0.001) into link 1 by hand
    m1, lc1 = P["m1"], P["lc1"]
    ms, cs = 0.4, np.array([0.0, 0.1, 0.0])
    c1 = np.array([lc1, 0, 0])
    mt = m1 + ms
    ct = (m1 * c1 + ms * cs) / mt
    def shift(m, c):  # parallel axis from c to ct
        r = c - ct
        return m * (r @ r * np.eye(3) - np.outer(r, r))
    Ib = np.diag([0.01, 0.07, P["I1"]]) + shift(m1, c1) + np.diag([0.001] * 3) + shift(ms, cs)
    desc["joints"][0]["inertial"] = {
        "mass": mt, "com": [float(x) for x in ct],
        "inertia": {"ixx": float(Ib[0, 0]), "iyy": float(Ib[1, 1]), "izz": float(Ib[2, 2]),
                    "ixy": float(Ib[0, 1]), "ixz": float(Ib[0, 2]), "iyz": float(Ib[1, 2])}}
    desc["gravity"] = [0.0, 0.0, -9.81]
    desc["tool"] = {"xyz": [P["l2"], 0, 0]}
    od = orc.oracle_from_file(write_yaml(tmp_path, "p", desc))
    for q in (np.array([0.3, -2.9]), np.array([3.5, 4.0]), RNG.uniform(-7, 7, 2)):
        qd, qdd = RNG.normal(size=2), RNG.normal(size=2)
        for f in ("fk", "J", "M", "G"):
            np.testing.assert_allclose(getattr(ou, f)(q), getattr(od, f)(q), atol=1e-12, err_msg=f)
        for f in ("C", "Jdot"):
            np.testing.assert_allclose(getattr(ou, f)(q, qd), getattr(od, f)(q, qd), atol=1e-12, err_msg=f)
        np.testing.assert_allclose(ou.rnea(q, qd, qdd), od.rnea(q, qd, qdd), atol=1e-12)
        Mc, Cc, _ = planar2_closed_form(q, qd)   # link 2 terms only: compare the (2,2) entry
        np.testing.assert_allclose(ou.M(q)[1, 1], Mc[1, 1], atol=1e-12)
    check_J_Jdot(ou, trials=2)


def test_tip_default_requires_single_leaf(tmp_path):
    with pytest.raises(ValueError, match="leaves"):
        orc.oracle_from_file(PANDA_URDF)
    with pytest.raises(ValueError, match="not below"):
        orc.urdf_oracle(BAXTER_URDF, "left_arm_mount", "right_gripper")


# ----------------------------------------------------------------- modified DH panda vs URDF
def test_panda_modified_dh_matches_urdf(tmp_path):
    """Franka's published (Craig) DH table vs the URDF: flange poses agree."""
    a = [0, 0, 0, 0.0825, -0.0825, 0, 0.088]
    d = [0.333, 0, 0.316, 0, 0.384, 0, 0]
    al = [0, -np.pi / 2, np.pi / 2, np.pi / 2, -np.pi / 2, np.pi / 2, np.pi / 2]
    rows = [{"name": f"panda_joint{i + 1}", "a": a[i], "d": d[i], "alpha": float(al[i])} for i in range(7)]
    desc = {"convention": "modified", "joints": rows, "tool": {"xyz": [0, 0, 0.107]}}
    od = oracle_from_file(write_yaml(tmp_path, "panda_dh", desc))
    ou = orc.urdf_oracle(PANDA_URDF, "panda_link0", "panda_link8")
    for _ in range(5):
        q = RNG.uniform(-2.5, 2.5, 7)
        np.testing.assert_allclose(od.fk(q), ou.fk(q), atol=1e-12)
        np.testing.assert_allclose(od.J(q), ou.J(q), atol=1e-12)


def test_dh_rejects_ambiguous_rows(tmp_path):
    desc = planar2_desc("standard")
    desc["joints"][0]["theta"] = 0.3
    with pytest.raises(ValueError):
        oracle_from_file(write_yaml(tmp_path, "bad", desc))


# ----------------------------------------------------------------- the repository's robots
ROBOT_FILES = sorted(ROBOTS_DIR.glob("*.yaml")) if ROBOTS_DIR.is_dir() else []


@pytest.mark.parametrize("path", ROBOT_FILES, ids=[p.stem for p in ROBOT_FILES])
def test_repository_robot_loads(path):
    o = oracle_from_file(path)
    desc = yaml.safe_load(path.read_text())
    if "convention" in desc:
        assert o.n == len(desc["joints"])
    q = RNG.uniform(-1, 1, o.n)
    M = o.M(q)
    assert np.linalg.eigvalsh(M).min() > 0, "M not positive definite"
    check_J_Jdot(o, trials=1)
