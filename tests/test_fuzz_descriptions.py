"""Fuzzing the description stage with mutated copies of the shipped robots.

Every shipped description (robots/*.yaml, and the URDFs they wrap) is mutated: values replaced
by other types, huge, tiny, non-finite or hostile text; keys and elements dropped, duplicated or
nested wrongly. Whatever comes out, ``robots.read(..., check_dynamics=True)`` either raises a
GeneratorError whose message names the file, or returns a chain whose mass matrix, computed by
the check stage's independent reference model (energies differenced along qd, no generated
code), is finite, symmetric and positive definite at random states. Deterministic
(derandomize) and bounded (150 examples in all).
"""

from __future__ import annotations

import copy
import math
import tempfile
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from generator import robots  # noqa: E402
from generator.errors import GeneratorError  # noqa: E402
from generator.reference import ReferenceModel  # noqa: E402

ROBOTS = Path(__file__).resolve().parent.parent / "robots"
YAMLS = sorted(ROBOTS.glob("*.yaml"))
WRAPPERS = [p for p in YAMLS if "urdf" in yaml.safe_load(p.read_text())]

SPECIAL: list[Any] = [
    1e308, -1e308, 1e-308, 5e-324, -0.0, 0, -1, 1e3, 1e6, 1e9, 10 ** 400, math.nan, math.inf, -math.inf,
    True, None, "", "pi/2", "-pi/2*1e308", "1/0", "__import__('os').system('echo X')", 'a"""b',
    "x\ny", "back\\slash", "ünï©ødé", "'; DROP", [], {}, [1, 2], [1e308, 0, 0], {"a": 1},
]
SPECIAL_TEXT = ["1e308", "-1e308", "nan", "inf", "-0", "", "1 2", "0 0 0 0", "abc", 'q"uote',
                "new\nline", "back\\slash", "ünï©ødé", "1e-320", "-1", "1e6", "0",
                "1e308 0 0", "0 -1e308 0.1", "1e200 1e200 1e200", "nan 0 0", "0 0 inf", "-0 -0 -0",
                "1e-300 0 0", "1e308", "1e300"]
NUMERIC_TEXT = ["1e308 0 0", "0 -1e308 0.1", "1e200 1e200 1e200", "1e308", "1e300", "-1e308",
                "1e-300", "-0", "0 0 0", "2e3 0 0"]
SETTINGS = dict(derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def _containers(node: Any, path: tuple = ()) -> list[tuple]:
    """Paths to every dict and list inside a loaded YAML document."""
    out = [path]
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for key, value in items:
        if isinstance(value, (dict, list)):
            out += _containers(value, path + (key,))
    return out


def _get(node: Any, path: tuple) -> Any:
    for key in path:
        node = node[key]
    return node


def _mutate_yaml(data: dict, draw) -> dict:
    data = copy.deepcopy(data)
    for _ in range(draw(st.integers(1, 3))):
        paths = _containers(data)
        parent = _get(data, paths[draw(st.integers(0, len(paths) - 1))])
        keys = list(parent.keys()) if isinstance(parent, dict) else list(range(len(parent)))
        if not keys:
            continue
        key = keys[draw(st.integers(0, len(keys) - 1))]
        op = draw(st.sampled_from(["replace", "replace", "replace", "drop", "duplicate", "nest",
                                   "scale", "rename"]))
        if op == "replace":
            parent[key] = draw(st.sampled_from(SPECIAL))
        elif op == "drop":
            del parent[key]
        elif op == "duplicate":
            if isinstance(parent, list):
                parent.insert(key, copy.deepcopy(parent[key]))
            else:
                parent[f"{key}"] = copy.deepcopy(parent[key])   # same key: a no-op for dicts
                parent[draw(st.sampled_from(["extra", "Joints", "inertial", "name"]))] = copy.deepcopy(parent[key])
        elif op == "nest":
            parent[key] = draw(st.sampled_from([[parent[key]], {"value": parent[key]}]))
        elif op == "scale" and isinstance(parent[key], (int, float)) and not isinstance(parent[key], bool):
            parent[key] = parent[key] * draw(st.sampled_from([1e300, -1e6, 1e-300, -1.0, 0.0]))
        elif op == "rename" and isinstance(parent, dict):
            parent[draw(st.sampled_from(['na"me', "name\n", "ünï", "name"]))] = parent.pop(key)
    return data


def _assert_outcome(path: Path, base: str | None = None, tip: str | None = None,
                    names: tuple[str, ...] = ()) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            chain = robots.read(path, base, tip, check_dynamics=True)
        except GeneratorError as exc:
            text = str(exc)
            assert any(n in text for n in (path.name,) + names), text
            return
    ref = ReferenceModel(chain)
    armature = np.diag([j.armature for j in chain.joints])
    rng = np.random.default_rng(0)
    for _ in range(2):
        q = rng.uniform(-np.pi, np.pi, chain.n)
        M = ref.mass_matrix_from_energy(q) + armature
        assert np.all(np.isfinite(M)), (path, M)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-12 * max(1.0, np.abs(M).max()))
        assert np.linalg.eigvalsh(M)[0] > 0, (path, np.linalg.eigvalsh(M))


@settings(max_examples=90, **SETTINGS)
@given(st.data())
def test_mutated_yaml_descriptions(data):
    source = YAMLS[data.draw(st.integers(0, len(YAMLS) - 1), label="robot")]
    original = yaml.safe_load(source.read_text())
    names = ()
    if isinstance(original.get("urdf"), str):
        urdf = (source.parent / original["urdf"]).resolve()
        original["urdf"] = str(urdf)
        names = (urdf.name,)
    mutated = _mutate_yaml(original, data.draw)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / source.name
        try:
            path.write_text(yaml.safe_dump(mutated, allow_unicode=True))
        except (ValueError, OverflowError):
            return
        _assert_outcome(path, names=names)


# Elements the dynamics read (visual and collision geometry is ignored by the reader).
DYNAMIC_TAGS = {"robot", "link", "joint", "inertial", "origin", "mass", "inertia", "axis", "limit",
                "dynamics", "parent", "child", "mimic"}


def _relevant(root: ET.Element) -> list[ET.Element]:
    return [el for el in root.iter() if el.tag in DYNAMIC_TAGS]


def _mutate_urdf(root: ET.Element, draw) -> None:
    elements = _relevant(root)
    for _ in range(draw(st.integers(1, 3))):
        op = draw(st.sampled_from(["attr", "attr", "attr", "drop", "duplicate", "nest"]))
        pool, texts = elements, SPECIAL_TEXT
        if op == "attr" and draw(st.booleans()):     # half the time: a number the dynamics read
            pool = [e for e in elements if e.tag in ("origin", "mass", "inertia", "axis")]
            texts = NUMERIC_TEXT
        el = pool[draw(st.integers(0, len(pool) - 1))]
        if op == "attr" and el.attrib:
            key = sorted(el.attrib)[draw(st.integers(0, len(el.attrib) - 1))]
            el.set(key, draw(st.sampled_from(texts)))
        elif op in ("drop", "duplicate", "nest") and el is not root:
            parent = next(p for p in root.iter() if el in list(p))
            if op == "drop":
                parent.remove(el)
            elif op == "duplicate":
                parent.append(copy.deepcopy(el))
            else:
                host = elements[draw(st.integers(0, len(elements) - 1))]
                if host is not el and el not in host.iter() and host is not parent:
                    parent.remove(el)
                    host.append(el)
        elements = _relevant(root)


@settings(max_examples=60, **SETTINGS)
@given(st.data())
def test_mutated_urdfs(data):
    wrapper = WRAPPERS[data.draw(st.integers(0, len(WRAPPERS) - 1), label="robot")]
    spec = yaml.safe_load(wrapper.read_text())
    urdf = (wrapper.parent / spec["urdf"]).resolve()
    root = ET.parse(urdf).getroot()          # our own shipped file
    _mutate_urdf(root, data.draw)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"{wrapper.stem}.urdf"
        path.write_bytes(ET.tostring(root))
        _assert_outcome(path, spec.get("base"), spec.get("tip"))
