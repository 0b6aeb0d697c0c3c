"""Argument types and the parser class every `vantage` command shares.

Options in physical units are checked at the boundary (finite, in range, with the unit named),
so that a typo fails in one line before any work starts (DESIGN.md section 5).
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import NoReturn

from vantage.core.model import limits

EXIT_OK = 0
EXIT_BAD_INPUT = 2
# The ranges a scene file may hold (one set everywhere: the reader, the app, the CLI).
MAX_CAMERAS = int(limits.CAMERA_COUNT.high)
MIN_CAMERAS = int(limits.CAMERA_COUNT.low)


class OneLineParser(argparse.ArgumentParser):
    """Usage errors in one line (DESIGN.md section 5), pointing at the command's --help."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def bounded_float(low: float, high: float, unit: str) -> Callable[[str], float]:
    """A finite number in [low, high] (argparse type), for options in physical units."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number of {unit}, got {text!r}") from None
        if not low <= value <= high:  # also rejects nan
            raise argparse.ArgumentTypeError(
                f"must be between {low:g} and {high:g} {unit}, got {text}"
            )
        return value

    return parse


def seed(text: str) -> int:
    """A seed for the optimizer's restarts: a whole number >= 0 (numpy's generators' range)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if not 0 <= value < 2**63:
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {value}")
    return value


def camera_count(text: str) -> int:
    """A camera count, `MIN_CAMERAS` to `MAX_CAMERAS` (the file reader's range)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < MIN_CAMERAS or value > MAX_CAMERAS:
        raise argparse.ArgumentTypeError(
            f"camera count must be {MIN_CAMERAS}..{MAX_CAMERAS}, got {value}"
        )
    return value
