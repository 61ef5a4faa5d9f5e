"""The paper's controller at its best: the com-zmp push-off's highest jump within the limits.

CMA-ES (the ``cma`` package) searches the push-off's parameters (:data:`SEARCH`: the COM
profile's jump height, duration and stroke, and the Eq. 15 coupling C1) from the paper's
crouch, the limits on (efforts times ``effort_scale``, ranges, a ground that only pushes,
friction) in the hybrid simulator. Each generation's candidates are cases of ``jumper sweep``
run on its executors (local processes or a Dask scheduler), one row of ``sweep.csv`` each; a
candidate counts when it is feasible (:func:`feasible`), and its score is its apex COM height.

CMA-ES works in the unit box (each parameter scaled to [0, 1] over its range), from the paper's
defaults, seeded: the same seed gives the same candidates, rows and best (every case is
deterministic to the byte).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from wbc.robot import JOINT_NAMES

from ..cases import SUMMARY_COLUMNS, format_cell
from ..exceptions import InvalidParameter
from ..executors import DaskExecutor, LocalExecutor
from ..parameters import JumpParameters

SEARCH: dict[str, tuple[float, float]] = {
    "jump_height": (0.05, 2.0),
    "pushoff_duration": (0.1, 0.6),
    "stroke": (0.1, 1.0),
    "C1": (-4.0, 0.0),
}
"""The parameters searched and their ranges (flat names, :data:`sim.parameters.FLAT`): the
profile's own bounds on the jump height and the stroke (past the leg's reach: the ranges stop
it), the push-off durations of a squat jump, and couplings of either size."""

INFEASIBLE = 1e3
"""The score CMA-ES minimizes for a candidate that is not feasible (a feasible one scores its
negated apex, a few metres at most): ranked below every feasible one."""

COLUMNS = ("generation", "case", *SEARCH, "status", "reason", *SUMMARY_COLUMNS, "feasible")
"""``search.csv``'s columns: a sweep row (case, the parameters, status, reason, the summary's
numbers), its generation before (the batch, for random samples) and whether it is feasible
after."""


@dataclass
class Search:
    """A search's outcome: CMA-ES's (:func:`paper_best`) or random (:func:`random_push_offs`).

    Attributes:
        parameters: the best feasible candidate's values (:data:`SEARCH` names), {} if none.
        apex: its apex COM height [m] (nan when no candidate was feasible).
        rows: every candidate's row (:data:`COLUMNS`, cells as text), in evaluation order.
        fixed: the parameters every case shares (controller, solver, contact, limits, efforts).
        method: ``cma-es`` or ``random``; seed: its seed.
        wall_time: seconds, the whole search; executor: where its cases ran (``local``, ``dask
            ADDRESS``).
    """

    parameters: dict
    apex: float
    rows: list[list[str]]
    fixed: dict
    method: str
    seed: int
    wall_time: float
    executor: str

    @property
    def feasible_rows(self) -> list[list[str]]:
        """The rows that count (:func:`feasible`)."""
        return [row for row in self.rows if row[-1] == "true"]

    def apexes(self) -> np.ndarray:
        """The feasible candidates' apex COM heights [m], in evaluation order."""
        at = COLUMNS.index("apex_com_z")
        return np.array([float(row[at]) for row in self.feasible_rows])

    def best_row(self) -> list[str]:
        """The best candidate's sweep row (without generation and feasibility), [] if none."""
        at = COLUMNS.index("apex_com_z")
        for row in self.feasible_rows:
            if float(row[at]) == self.apex:
                return row[1:-1]
        return []

    def values(self) -> dict:
        """The best candidate's whole parameters, as :func:`sim.simulate` takes them."""
        return {**self.fixed, **self.parameters}

    def simulate(self):
        """The best candidate re-simulated (a :class:`~sim.result.JumpResult`)."""
        from ..simulator import simulate

        values = self.values()
        choices = {k: values.pop(k) for k in ("controller", "solver", "contact")}
        return simulate(**choices, **values)


TORQUE_TOLERANCE = 1e-9
"""Relative slack on an effort when a row's peak torques are checked: the QP holds a binding
torque at its bound to its solver's tolerance (650.0000000000146 N m on a 650 N m knee)."""


def feasible(row: list[str], effort_scale: float = 1.0) -> bool:
    """Whether a candidate's sweep row counts: airborne and down again, its efforts kept.

    Landed, or fell after its touchdown, with every joint's peak torque over the whole jump
    within its effort times ``effort_scale`` (:data:`TORQUE_TOLERANCE`): its apex counts. An
    error (a profile out of range), a push-off that slipped, fell or never left the ground do
    not.
    """
    import wbc

    cell = dict(zip(COLUMNS[1:-1], row, strict=True))
    if not (
        cell["status"] in ("landed", "fallen")
        and cell["apex_com_z"] != ""
        and cell["touchdown_time"] != ""
    ):
        return False
    efforts = wbc.jumper.load_models().effort_limit * effort_scale * (1.0 + TORQUE_TOLERANCE)
    peaks = [float(cell[f"peak_tau_{joint}"]) for joint in JOINT_NAMES]
    return all(peak <= effort for peak, effort in zip(peaks, efforts, strict=True))


def _to_values(z) -> dict:
    return {
        name: float(lo + min(max(float(u), 0.0), 1.0) * (hi - lo))
        for u, (name, (lo, hi)) in zip(z, SEARCH.items(), strict=True)
    }


def _to_unit(values: dict) -> list[float]:
    return [(values[name] - lo) / (hi - lo) for name, (lo, hi) in SEARCH.items()]


class _Cases:
    """The search's cases on a sweep's executor, started once; :meth:`batch` runs a batch."""

    def __init__(self, effort_scale, contact, workers, scheduler, batch: int):
        if not (
            isinstance(effort_scale, int | float)
            and not isinstance(effort_scale, bool)
            and 0.0 < effort_scale <= 1.0
        ):
            raise InvalidParameter("effort_scale", effort_scale, "a factor in (0, 1]")
        if contact not in ("physical", "ideal"):
            raise InvalidParameter("contact", contact, "physical or ideal")
        self.effort_scale = float(effort_scale)
        self.fixed = {
            "controller": "com-zmp",
            "solver": "qp",
            "contact": contact,
            "limits": True,
            "effort_scale": self.effort_scale,
        }
        self.rows: list[list[str]] = []
        self.best_apex = -math.inf
        self.best: dict = {}  # the best feasible candidate's values, {} before one
        self.started = time.time()
        self.executor = (
            DaskExecutor(scheduler) if scheduler is not None else LocalExecutor(workers, batch)
        )

    def __enter__(self):
        self.executor.start()
        return self

    def __exit__(self, *exc):
        self.executor.close()

    def batch(self, label: int, candidates: list[dict]) -> list[float | None]:
        """Run ``candidates`` (:data:`SEARCH` values); each one's apex if feasible, else None."""
        first, names = len(self.rows), list(SEARCH)
        jobs = [(first + i, {**self.fixed, **v}, names, None) for i, v in enumerate(candidates)]
        done = {int(row[0]): row for row in self.executor.run(jobs)}
        at = 1 + len(names) + 2 + SUMMARY_COLUMNS.index("apex_com_z")
        apexes = []
        for i, values in enumerate(candidates):
            row = done[first + i]
            ok = feasible(row, self.effort_scale)
            self.rows.append([str(label), *row, format_cell(ok)])
            apex = float(row[at]) if ok else None
            if apex is not None and apex > self.best_apex:
                self.best_apex, self.best = apex, values
            apexes.append(apex)
        return apexes

    def outcome(self, method: str, seed: int) -> Search:
        return Search(
            parameters=self.best,
            apex=self.best_apex if self.best else math.nan,
            rows=self.rows,
            fixed=self.fixed,
            method=method,
            seed=seed,
            wall_time=time.time() - self.started,
            executor=self.executor.name,
        )


def _integer(name: str, value, least: int, most: int | None = None) -> None:
    if (
        isinstance(value, bool)
        or not isinstance(value, int)
        or value < least
        or (most is not None and value > most)
    ):
        expected = f"an integer in [{least}, {most}]" if most else f"an integer >= {least}"
        raise InvalidParameter(name, value, expected)


def paper_best(
    effort_scale: float = 1.0,
    contact: str = "physical",
    *,
    seed: int = 1,
    generations: int = 40,
    popsize: int = 12,
    sigma: float = 0.25,
    workers: int | None = None,
    scheduler: str | None = None,
) -> Search:
    """CMA-ES over the com-zmp push-off's :data:`SEARCH` parameters: the highest feasible apex.

    Args:
        effort_scale: factor on the URDF's efforts, in (0, 1].
        contact: ``physical`` (the toe passive) or ``ideal``.
        seed: CMA-ES's seed, an integer >= 1 (its 0 would mean "from the clock").
        generations, popsize: CMA-ES's iterations and candidates per iteration.
        sigma: CMA-ES's initial step in the unit box, in (0, 1).
        workers: local worker processes (default: every core); ignored with ``scheduler``.
        scheduler: a Dask distributed scheduler's address: the cases run on its workers.

    Raises:
        InvalidParameter: a bad argument (nothing runs).
        SweepError: the executor cannot start (a scheduler that cannot be reached).
    """
    import cma

    _integer("seed", seed, 1)
    _integer("generations", generations, 1, 10_000)
    _integer("popsize", popsize, 4, 256)
    if not (isinstance(sigma, int | float) and not isinstance(sigma, bool) and 0 < sigma < 1):
        raise InvalidParameter("sigma", sigma, "a step in (0, 1)")
    defaults = JumpParameters().flat()
    x0 = _to_unit({name: defaults[name] for name in SEARCH})
    options = {"seed": seed, "popsize": popsize, "bounds": [0.0, 1.0], "verbose": -9}
    strategy = cma.CMAEvolutionStrategy(x0, float(sigma), options)
    with _Cases(effort_scale, contact, workers, scheduler, popsize) as cases:
        for generation in range(generations):
            candidates = strategy.ask()
            apexes = cases.batch(generation, [_to_values(z) for z in candidates])
            strategy.tell(candidates, [INFEASIBLE if a is None else -a for a in apexes])
        return cases.outcome("cma-es", seed)


def random_push_offs(
    effort_scale: float = 1.0,
    contact: str = "physical",
    *,
    feasible_count: int = 200,
    seed: int = 0,
    batch: int = 32,
    most: int = 5000,
    workers: int | None = None,
    scheduler: str | None = None,
) -> Search:
    """Seeded random push-offs (uniform over :data:`SEARCH`) until ``feasible_count`` are feasible.

    The optimum's empirical check: it should jump higher than each of them (same limits).

    Raises:
        InvalidParameter: a bad argument; fewer than ``feasible_count`` feasible in ``most``
            candidates (nothing is returned).
    """
    _integer("feasible_count", feasible_count, 1, 100_000)
    _integer("seed", seed, 0)
    _integer("batch", batch, 1, 10_000)
    _integer("most", most, feasible_count, 1_000_000)
    rng = np.random.default_rng(seed)
    with _Cases(effort_scale, contact, workers, scheduler, batch) as cases:
        found, label = 0, 0
        while found < feasible_count:
            if len(cases.rows) >= most:
                raise InvalidParameter(
                    "most", most, f"more candidates: {found} of {feasible_count} were feasible"
                )
            size = min(batch, most - len(cases.rows))
            candidates = [_to_values(z) for z in rng.random((size, len(SEARCH)))]
            found += sum(a is not None for a in cases.batch(label, candidates))
            label += 1
        search = cases.outcome("random", seed)
    keep, count = [], 0  # exactly feasible_count feasible rows: those after it are dropped
    for row in search.rows:
        if count == feasible_count:
            break
        keep.append(row)
        count += row[-1] == "true"
    search.rows = keep
    at = COLUMNS.index("apex_com_z")
    best = max(search.feasible_rows, key=lambda r: float(r[at]))
    search.apex = float(best[at])
    search.parameters = {n: float(best[COLUMNS.index(n)]) for n in SEARCH}
    return search


SEARCH_FILES = ("search.csv", "search.json")
"""What a search writes into its folder, beside ``best/`` (the best candidate's case files)."""


def _owned_search_files(out) -> set[str]:
    from ..outputs.files import files_record, proven, read_json

    doc = read_json(out / "search.json", {"method", "fixed", "apex", "files"})
    return {"search.json", *proven(out, files_record(doc))} if doc is not None else set()


def check_search_folder(out) -> None:
    """Raise OutputError where a search into ``out`` would replace a file not jumper's.

    ``search.csv``, ``search.json``, or the case files in ``out/best``; nothing is touched.
    """
    from pathlib import Path

    from ..exceptions import OutputError
    from ..outputs import check_case_folder, check_owned

    out = Path(out)
    if out.exists() or out.is_symlink():
        if not out.is_dir():
            raise OutputError(out, "exists and is not a folder")
        check_owned(out, SEARCH_FILES, _owned_search_files(out))
    check_case_folder(out / "best")


def write_search(search: Search, out, animation: bool = True) -> list:
    """Write a search into ``out``; the paths written.

    ``search.csv`` (every candidate's row, :data:`COLUMNS`), ``search.json`` (the search, its
    best, the SHA-256 of ``search.csv``) and the best candidate re-simulated into ``out/best/``
    (:func:`~sim.outputs.write_case`).

    Raises:
        OutputError: :func:`check_search_folder` refuses ``out`` (checked before anything is
            written).
    """
    import json

    from ..outputs import prepare_out_dir, sha256_of, write_case, write_text
    from ..outputs.files import json_safe
    from ..sweeps.store import csv_line

    check_search_folder(out)
    out = prepare_out_dir(out)
    written = []
    if search.parameters:
        best = prepare_out_dir(out / "best")
        written += write_case(search.simulate(), best, animation=animation)
    table = out / "search.csv"
    written.append(write_text("".join(csv_line(r) for r in [list(COLUMNS), *search.rows]), table))
    info = {
        "method": search.method,
        "seed": search.seed,
        "fixed": search.fixed,
        "search": {name: list(bounds) for name, bounds in SEARCH.items()},
        "parameters": search.parameters,
        "apex": search.apex,
        "candidates": len(search.rows),
        "feasible": len(search.feasible_rows),
        "wall_time": round(search.wall_time, 3),
        "executor": search.executor,
        "files": {"search.csv": sha256_of(table)},
    }
    text = json.dumps(json_safe(info), indent=2) + "\n"
    written.append(write_text(text, out / "search.json"))
    return written
