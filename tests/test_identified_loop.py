"""Computed torque before and after identification (controllers/experiments/identified.py)."""

from __future__ import annotations

import json

from controllers.experiments import identified
from generator.identify_experiment import Perturbation, experiment


def test_identification_closes_the_loop_on_planar2(tmp_path):
    exp = experiment("planar2", Perturbation(seed=3), out=tmp_path / "ident", plots=False,
                     samples=100, iterations=20)
    loop = identified.run_identified_loop("planar2", exp.identified_description,
                                          exp.true_description, "circle")
    m = loop.metrics()
    nominal, ident, exact = (m[k]["rms_tip_error_mm"] for k in ("nominal", "identified", "exact"))
    assert exact < ident < nominal
    assert ident < 0.05 * nominal                       # identification removes most of the error
    assert ident < 0.05 * m["pd_gravity (nominal)"]["rms_tip_error_mm"]
    assert m["plant"]["plant_model"] == str(exp.true_description)
    json.dumps(m)
    assert identified.plot(loop, tmp_path / "loop.png").stat().st_size > 0
