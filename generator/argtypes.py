"""argparse types for bounded command-line numbers, shared by cli.py and controllers/.

A value outside its range, nan, inf or text that is not a number is argparse's one-line usage
error naming the option (``--rate: must be > 0 and <= 100000, got 1e12``), never a division by
zero, an int() of nan or a request for terabytes. Light on purpose: argparse and math only.
"""

from __future__ import annotations

import argparse
import math
from typing import Callable

SEED_MAX = 2 ** 63 - 1      # random seeds: whole numbers in [0, SEED_MAX]


def _range_text(low: float, high: float, above: bool, integer: bool) -> str:
    """'>= 1 and <= 1,000' style text of the valid range (whole numbers with thousands commas)."""
    def fmt(x: float) -> str:
        return f"{int(x):,}" if integer else f"{x:g}"
    text = f"{'a whole number ' if integer else ''}{'>' if above else '>='} {fmt(low)}"
    if math.isfinite(high):
        return f"{text} and <= {fmt(high)}"
    return text if integer else f"{text} and finite"


def number(low: float, high: float = math.inf, *, above: bool = False,
           integer: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number in [low, high], or in (low, high] with ``above``; a
    whole number (int) with ``integer``. Anything else raises ArgumentTypeError, which argparse
    reports as one line naming the option."""
    def parse(text: str) -> float:
        try:
            value: float = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected {'a whole number' if integer else 'a number'}, got {text!r:.40}") from None
        if not (math.isfinite(value) and (value > low if above else value >= low) and value <= high):
            raise argparse.ArgumentTypeError(
                f"must be {_range_text(low, high, above, integer)}, got {text:.40}")
        return value
    parse.__name__ = "whole number" if integer else "number"
    return parse


def whole(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: a whole number in [low, high] (number with integer=True)."""
    return number(low, high, integer=True)  # type: ignore[return-value]


def seed() -> Callable[[str], int]:
    """An argparse type: a random seed, a whole number in [0, SEED_MAX]."""
    return whole(0, SEED_MAX)


__all__ = ["number", "whole", "seed", "SEED_MAX"]
