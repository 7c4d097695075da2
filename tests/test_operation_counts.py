"""Operation counts of the emitted functions must not grow past their recorded values.

The counts (casadi_functions.count_operations of each function as emitted, CasADi's common
subexpression elimination included) are deterministic for a given derivation and CasADi
version. A count above its entry below means the derivation got more expensive: find out why.

When a count goes down on purpose, record the new values: run

    python tests/test_operation_counts.py

from the repository root and paste the printed table over RECORDED.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import generator  # noqa: E402
from generator.casadi_functions import build_functions  # noqa: E402
from generator.derive import derive  # noqa: E402

# Recorded with CasADi 3.8.2 from this repository's derivation (see the module docstring).
RECORDED: dict[str, dict[str, int]] = {
    "baxter_left": {"fk": 223, "J": 226, "Jdot": 662, "M": 745, "C": 3403, "G": 122, "bias": 954, "inverse_dynamics": 1000, "forward_dynamics": 1927, "all": 4115},
    "panda": {"fk": 143, "J": 161, "Jdot": 532, "M": 409, "C": 2798, "G": 95, "bias": 727, "inverse_dynamics": 747, "forward_dynamics": 1352, "all": 3364},
    "puma560": {"fk": 119, "J": 77, "Jdot": 394, "M": 205, "C": 1752, "G": 44, "bias": 361, "inverse_dynamics": 430, "forward_dynamics": 741, "all": 2116},
    "sawyer": {"fk": 229, "J": 233, "Jdot": 626, "M": 696, "C": 3243, "G": 134, "bias": 908, "inverse_dynamics": 948, "forward_dynamics": 1819, "all": 3900},
    "ur5": {"fk": 126, "J": 99, "Jdot": 395, "M": 204, "C": 1377, "G": 47, "bias": 386, "inverse_dynamics": 413, "forward_dynamics": 737, "all": 1735},
}


def operation_counts(robot: str) -> dict[str, int]:
    """Operations of every core function of a shipped robot, as emitted."""
    specs = build_functions(derive(generator.read(robot)))
    return {name: spec.operations for name, spec in specs.items()}


@pytest.mark.parametrize("robot", sorted(RECORDED))
def test_operation_counts_do_not_grow(robot: str) -> None:
    counts = operation_counts(robot)
    assert set(counts) == set(RECORDED[robot]), (
        f"{robot}: the function set changed ({sorted(counts)}); record the table again "
        "(python tests/test_operation_counts.py)")
    grown = {name: (RECORDED[robot][name], n) for name, n in counts.items() if n > RECORDED[robot][name]}
    assert not grown, (
        f"{robot}: operation counts grew past their recorded values (recorded -> now): "
        + ", ".join(f"{k} {a} -> {b}" for k, (a, b) in sorted(grown.items()))
        + ". If the growth is intended, say why in the commit and record the table again "
        "(python tests/test_operation_counts.py).")


def main() -> int:
    """Print the current counts as the RECORDED table."""
    print("RECORDED: dict[str, dict[str, int]] = {")
    for robot in sorted(RECORDED):
        row = ", ".join(f'"{k}": {v}' for k, v in operation_counts(robot).items())
        print(f'    "{robot}": {{{row}}},')
    print("}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
