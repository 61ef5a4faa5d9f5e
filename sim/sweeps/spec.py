"""A sweep's definition: its parameters, their values from text, the grids and samples."""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..cases import SUMMARY_COLUMNS, format_cell
from ..exceptions import InvalidParameter, SweepError
from ..parameters import FLAT, JumpParameters
from ..schema import Status
from ..toe.controllers import CONTACTS, CONTROLLERS, SOLVERS
from ..toe.limit_controllers import PRIORITIES

CHOICES: dict[str, tuple[str, ...]] = {
    "controller": CONTROLLERS,
    "solver": SOLVERS,
    "contact": CONTACTS,
    "priorities": PRIORITIES,
    "foot": ("toe", "human"),
    "impact_joints": ("locked", "free"),
}
"""The sweep parameters whose values are names."""

INTEGERS = ("substeps", "stance_substeps", "noise_seed")
BOOLEANS = ("limits",)
PROFILE = ("jump_height", "pushoff_duration", "stroke")
"""The profile's parameters: a value is checked with the others of its case (a height the
stroke and duration cannot give is that case's error, not the sweep's)."""

PARAMETERS: tuple[str, ...] = (
    "controller",
    "solver",
    "contact",
    "priorities",
    "foot",
    *(name for name in FLAT if name != "crouch"),
)
"""Every sweep parameter (the crouch, three angles, is not one)."""


def parameter_ranges() -> list[tuple[str, str, str]]:
    """Every sweep parameter: its name, its default and what it takes (its range).

    The range is the parameter's own validator's: each value is checked where it is defined
    (:mod:`sim.parameters`), and a value none takes (NaN) makes it say what it expects.
    """
    defaults = JumpParameters().flat()
    out = [(n, "", "one of " + ", ".join(CHOICES[n])) for n in PARAMETERS if n not in FLAT]
    for name in (n for n in PARAMETERS if n in FLAT):
        try:
            probe: dict[str, Any] = {name: math.nan}
            JumpParameters(**probe)
        except InvalidParameter as exc:
            expected = exc.expected
        else:
            raise SweepError(f"{name} takes NaN: its range cannot be told")
        out.append((name, repr(defaults[name]), expected))
    return out


STATUSES: tuple[str, ...] = (*(status.value for status in Status), "error")
"""A row's status: how its jump ended (:class:`sim.schema.Status`), or ``error`` (no run)."""
MAX_CASES = 100_000
"""The most cases a sweep runs (grid points times samples): a case is a whole jump (0.5-5 s on
a core), so 100k are days of a workstation; above, the sweep is refused before anything is
built (a billion samples ran out of memory after 41 s, a 1000 x 1000 grid grew to 2.6 GB)."""


def parse_value(name: str, text) -> object:
    """A sweep parameter's value from its text (or a Python value), checked on its own.

    Raises:
        SweepError: an unknown parameter, or a value that does not parse as the parameter's
            kind.
        InvalidParameter: a value out of the parameter's range.
    """
    if name not in PARAMETERS:
        raise SweepError(f"unknown parameter {name!r}; sweep parameters: {', '.join(PARAMETERS)}")
    raw = text.strip() if isinstance(text, str) else text
    if name in CHOICES:
        if raw not in CHOICES[name]:
            raise SweepError(f"{name}={raw!r}: expected one of {', '.join(CHOICES[name])}")
        return raw
    if name in BOOLEANS:
        if isinstance(raw, bool):
            return raw
        if isinstance(raw, str) and raw.lower() in ("true", "false"):
            return raw.lower() == "true"
        raise SweepError(f"{name}={raw!r}: expected true or false")
    value: int | float
    try:
        if name in INTEGERS:
            if isinstance(raw, float) or isinstance(raw, bool):
                raise ValueError
            value = int(raw)
        else:
            if isinstance(raw, bool):
                raise ValueError
            value = float(raw)
    except (TypeError, ValueError):
        kind = "an integer" if name in INTEGERS else "a number"
        raise SweepError(f"{name}={raw!r}: expected {kind}") from None
    if name in PROFILE:
        if not (math.isfinite(value) and value > 0):
            raise InvalidParameter(name, value, "a finite value > 0")
    else:
        flat: dict[str, Any] = {name: value}
        JumpParameters(**flat)  # the parameter's own range
    return value


def parse_grid(text: str) -> tuple[str, tuple]:
    """``"NAME=V1,V2,..."`` -> ``(NAME, (V1, V2, ...))``, each value parsed and checked."""
    name, equals, values = text.partition("=")
    name = name.strip()
    if not equals or not name:
        raise SweepError(f"--grid {text!r}: expected NAME=V1,V2,...")
    items = [v for v in values.split(",")]
    if not values.strip() or any(not v.strip() for v in items):
        raise SweepError(f"--grid {text!r}: expected NAME=V1,V2,... (an empty value)")
    return name, tuple(parse_value(name, v) for v in items)


def parse_random(text: str) -> tuple[str, float, float]:
    """``"NAME=LO:HI"`` -> ``(NAME, LO, HI)`` for a real-valued parameter, LO < HI."""
    name, equals, bounds = text.partition("=")
    name = name.strip()
    lo_text, colon, hi_text = bounds.partition(":")
    if not equals or not colon or not name:
        raise SweepError(f"--random {text!r}: expected NAME=LO:HI")
    return (name, *_random_range(name, lo_text, hi_text))


def _random_range(name: str, lo, hi) -> tuple[float, float]:
    if name in CHOICES or name in BOOLEANS or name in INTEGERS:
        raise SweepError(f"random {name}: not a real-valued parameter (sweep it with a grid)")
    lo, hi = parse_value(name, lo), parse_value(name, hi)
    if not lo < hi:
        raise SweepError(f"random {name}={lo}:{hi}: expected LO < HI")
    return lo, hi


@dataclass(frozen=True)
class SweepSpec:
    """What a sweep runs: its grids, its random parameters, the samples and their seed.

    Build it with :meth:`build`, which checks every parameter and value.
    """

    grids: tuple[tuple[str, tuple], ...] = ()
    randoms: tuple[tuple[str, float, float], ...] = ()
    samples: int = 0
    seed: int = 0

    @classmethod
    def build(cls, grid=None, random=None, samples: int = 0, seed: int = 0) -> SweepSpec:
        """Check and build a sweep.

        Args:
            grid: parameter -> values (a dict, or pairs); the first is the outermost loop.
            random: parameter -> ``(lo, hi)``, sampled uniformly ``samples`` times.
            samples: the number of random samples (needs ``random``; > 0 with it).
            seed: the random samples' seed (an integer >= 0).

        Raises:
            SweepError: nothing to sweep, a parameter twice, an empty grid, samples without
                random parameters (or none with them), a bad seed.
            InvalidParameter: a value out of its parameter's range.
        """
        grids = []
        for label, given in (("grid", grid), ("random", random)):
            if given is not None and not isinstance(given, Mapping | list | tuple):
                raise SweepError(f"{label} {given!r}: expected a mapping parameter -> values")
        try:
            grid, random = dict(grid or {}), dict(random or {})
        except (TypeError, ValueError):
            raise SweepError(
                f"grid {grid!r} or random {random!r}: expected a mapping parameter -> values"
            ) from None
        for name, bounds in random.items():
            pair = () if isinstance(bounds, str) or not isinstance(bounds, Iterable) else bounds
            random[name] = pair = tuple(pair)
            if len(pair) != 2:
                raise SweepError(f"random {name}={bounds!r}: expected a pair (LO, HI)")
        for name, values in grid.items():
            if isinstance(values, str) or not isinstance(values, Iterable):
                values = (values,)  # one value: a fixed parameter
            values = tuple(values)
            if not values:
                raise SweepError(f"grid {name}: no values")
            grids.append((name, tuple(parse_value(name, v) for v in values)))
        randoms = [(name, *_random_range(name, *bounds)) for name, bounds in random.items()]
        names = [g[0] for g in grids] + [r[0] for r in randoms]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise SweepError(f"parameter {twice[0]!r} is swept twice")
        if not names:
            raise SweepError("nothing to sweep: give a grid or random parameters")
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 0:
            raise SweepError(f"samples {samples!r}: expected an integer >= 1")
        if randoms and samples < 1:
            raise SweepError(f"samples {samples}: expected an integer >= 1 with random parameters")
        if samples and not randoms:
            raise SweepError(f"samples {samples}: no random parameter to sample (give random)")
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SweepError(f"seed {seed!r}: expected an integer >= 0")
        if samples > MAX_CASES:
            raise SweepError(f"samples {samples}: expected at most {MAX_CASES}")
        total = math.prod(len(values) for _, values in grids) * max(samples, 1)
        if total > MAX_CASES:
            sizes = " x ".join(str(len(v)) for _, v in grids) + (f" x {samples}" if samples else "")
            raise SweepError(
                f"{total} cases ({sizes.removeprefix(' x ')}): a sweep runs at most {MAX_CASES}"
            )
        return cls(tuple(grids), tuple(randoms), samples, seed)

    @property
    def names(self) -> list[str]:
        """The swept parameters, grids first: the columns after ``case``."""
        return [g[0] for g in self.grids] + [r[0] for r in self.randoms]

    @property
    def columns(self) -> list[str]:
        """The columns of ``sweep.csv``."""
        return ["case", *self.names, "status", "reason", *SUMMARY_COLUMNS]

    def cases(self) -> list[dict]:
        """Every case's parameters, in case order."""
        rng = np.random.default_rng(self.seed)
        samples = [
            {name: float(rng.uniform(lo, hi)) for name, lo, hi in self.randoms}
            for _ in range(self.samples)
        ] or [{}]
        points = itertools.product(*(values for _, values in self.grids))
        grid_names = [g[0] for g in self.grids]
        return [
            {**dict(zip(grid_names, point, strict=True)), **sample}
            for point in points
            for sample in samples
        ]

    def to_json(self) -> dict:
        """The definition as ``sweep.json`` holds it (and ``--resume`` checks)."""
        return {
            "grids": {name: [format_cell(v) for v in values] for name, values in self.grids},
            "random": {name: [lo, hi] for name, lo, hi in self.randoms},
            "samples": self.samples,
            "seed": self.seed,
        }
