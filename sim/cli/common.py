"""What the commands share: the parser's class, argument types, the usage error."""

from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path


class Parser(argparse.ArgumentParser):
    """argparse's parser, its errors one line and exit 2, a negative number a value."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # a value that starts as a number is one, not an option: argparse's own test knows only
        # -1 and -1.5, so "--dt -1e-3" was answered "expected one argument" and the range check
        # never spoke (also -inf, -nan, "--crouch -0.5,-2,1.4"); jumper has no option "-<digit>"
        self._negative_number_matcher = re.compile(r"^-(?:\d|\.\d|inf|nan)", re.IGNORECASE)

    def error(self, message):
        """One line on stderr, exit 2."""
        sys.stderr.write(f"jumper: error: {message}\n")
        raise SystemExit(2)


def folder_name(text: str) -> Path:
    """An output folder's name: not empty (``--out ''`` would write into the current folder)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"{text!r}: expected a folder name, not an empty one")
    return Path(text)


def angles_of(text: str) -> tuple[float, float, float]:
    """``"0.5,-2.0,1.4"`` -> three angles [rad]."""
    try:
        values = tuple(float(x) for x in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3:
        raise argparse.ArgumentTypeError(
            f"invalid crouch {text!r}: expected three angles BETA,GAMMA,DELTA [rad]"
        )
    return values


def whole_number(kind: str, lo: int, hi: float, expected: str):
    """An argparse type: a whole number in [lo, hi], else "invalid <kind> ...: expected ..."."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = None
        if value is None or not lo <= value <= hi:
            raise argparse.ArgumentTypeError(f"invalid {kind} {text!r}: expected {expected}")
        return value

    return parse


port_number = whole_number("port", 0, 65535, "0..65535")
positive_int = whole_number("count", 1, math.inf, "1, 2, ...")


class UsageError(Exception):
    """A command that cannot run as asked: options that cannot go together, no source tree."""
