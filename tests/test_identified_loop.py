"""Computed torque before and after identification (controllers/experiments/identified.py)."""

from __future__ import annotations

import json

from controllers.experiments import identified
from generator.identify_experiment import Perturbation, experiment


def test_identification_closes_the_loop_on_planar2(tmp_path):
    """The experiment's defaults (20 periods, q differentiated by the periodic fit) on planar2:
    computed torque with the identified model is within 2x of the exact model's error, rms and
    max (issue 12's target; 1.2x and 1.1x when written, 11x and 4.5x with the previous
    2 periods and Savitzky-Golay differentiation)."""
    exp = experiment("planar2", Perturbation(seed=3), out=tmp_path / "ident", plots=False,
                     samples=100, iterations=20)
    loop = identified.run_identified_loop("planar2", exp.identified_description,
                                          exp.true_description, "circle")
    m = loop.metrics()
    rms = {k: m[k]["rms_tip_error_mm"] for k in ("nominal", "identified", "exact")}
    peak = {k: m[k]["max_tip_error_mm"] for k in ("nominal", "identified", "exact")}
    assert rms["identified"] < 2 * rms["exact"], rms
    assert peak["identified"] < 2 * peak["exact"], peak
    assert rms["identified"] < 0.01 * rms["nominal"]
    assert rms["identified"] < 0.01 * m["pd_gravity (nominal)"]["rms_tip_error_mm"]
    assert m["plant"]["plant_model"] == str(exp.true_description)
    json.dumps(m)
    assert identified.plot(loop, tmp_path / "loop.png").stat().st_size > 0
