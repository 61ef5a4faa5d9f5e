"""The recorder: a row of ``trajectory.csv`` per control step, and the summary made from them."""

from __future__ import annotations

import itertools
import math
from typing import TYPE_CHECKING, Protocol

import numpy as np
import pinocchio as pin

from wbc.robot import JOINT_NAMES, JumperModels

from .parameters import MODEL_ERROR_KEYS, SCENARIO_KEYS, JumpParameters
from .result import JumpSummary, target_missed
from .schema import COLUMNS, FAILED, Phase, Status

if TYPE_CHECKING:  # hybrid.py imports this module
    from .hybrid import HybridPhase

_ACCELERATIONS = slice(COLUMNS.index("a_xF"), COLUMNS.index("a_delta") + 1)
_TAIL = COLUMNS.index("tau_alpha")  # tau_alpha ... tau_alpha_required: what the statistics read
_END = len(COLUMNS)  # a scenario's own columns come after
_AT = {name: i - _TAIL for i, name in enumerate(COLUMNS) if i >= _TAIL}
_JOINT_TORQUES = slice(_AT["tau_beta"], _AT["tau_delta"] + 1)


class Scenario(Protocol):
    """What a scenario adds to the paper's rows and summary (the toe jump adds nothing).

    ``columns``: its own columns, after :data:`~sim.schema.COLUMNS` (each phase's
    ``contact_columns`` gives their values); ``parameter_keys``: the flat parameters it
    uses, in the summary's ``parameters`` only in its runs; :meth:`summary`: its keys of the
    summary, from the recorder's rows and :attr:`Recorder.events`.
    """

    columns: tuple[str, ...]
    parameter_keys: tuple[str, ...]

    def summary(self, recorder: Recorder) -> dict:
        """The scenario's keys of the summary (``foot`` among them)."""
        ...


class Recorder:
    """Rows in :data:`~sim.schema.COLUMNS` order, and the summary's statistics from them.

    Each phase announces itself (:meth:`begin`) and hands every state to :meth:`record`; the
    phases' events report :meth:`take_off` and :meth:`touch_down`; :meth:`finish` reduces the
    rows to the summary's peaks and extremes (rows of phases in contact for the ground force,
    push-off phases for the ``pushoff_*`` values, airborne phases for the apex), marks the last
    row and returns the typed summary.

    Args:
        models: the jumper's models at the start (effort limits).
        controller, solver, contact: the run's choices, for the summary.
        params: the run's parameters, for the summary.
    """

    def __init__(
        self,
        models: JumperModels,
        controller: str,
        solver: str,
        contact: str,
        params: JumpParameters,
        priorities: str = "hard-soft",
        scenario: Scenario | None = None,
    ):
        self.models = models
        self.priorities = priorities
        self.scenario = scenario
        self.columns = [*COLUMNS, *(scenario.columns if scenario else ())]
        self.events: dict[str, float] = {}  # a scenario's own events, by name (mark)
        self.impacts: list[dict] = []  # a scenario's record of each impact (kept for the API)
        self.controller, self.solver, self.contact = controller, solver, contact
        self.params = params
        # the rise the run asks for: the profile's, or a custom push-off's own
        # (``factory.requested_jump_height``; None: it asks for none)
        self.requested: float | None = params.push_off.jump_height
        self.rows: list[list] = []
        # each phase and the index of its first row
        self.phases: list[tuple[HybridPhase, int]] = []
        self.takeoff_time: float | None = None
        self.takeoff_com_velocity: list[float] | None = None
        self.takeoff_com_z: float | None = None
        self.touchdown_time: float | None = None
        # per step of a limits QP: (phase, its active rows per limit, its stacked task residual
        # in push-off, else None); reduced once, at the end (:meth:`_limit_statistics`)
        self._limit_steps: list[tuple] = []

    def _limits(self, phase, qp) -> None:
        """Keep what the summary counts of a limits QP's answer (reduced at the end)."""
        residual = qp.residuals if phase.pushoff else None
        self._limit_steps.append((phase.name, qp.active_limits, residual))

    def _limit_statistics(self) -> tuple[dict[str, dict[str, int]], dict[str, float]]:
        """Per phase, the steps each limit is active; the push-off's largest task residuals.

        Keys in the order they first appear; a residual is ``sqrt`` of the largest sum of squares
        (the largest ``||A q̈ - b||``: the square root is monotone).
        """
        active: dict[str, dict[str, int]] = {}
        residual: dict[str, float] = {}
        steps = self._limit_steps
        for (phase, names), grouped in itertools.groupby(steps, key=lambda s: (s[0], tuple(s[1]))):
            group = list(grouped)
            at_bound = np.array([tuple(s[1].values()) for s in group]).reshape(len(group), -1)
            counts = active.setdefault(str(phase), {})
            for name, n in zip(names, (at_bound > 0).sum(axis=0).tolist(), strict=True):
                counts[name] = counts.get(name, 0) + n
            residuals = [s[2] for s in group if s[2] is not None]
            if residuals:
                stacked = np.array([r.stacked for r in residuals])
                for name, (a, b) in residuals[0].ranges.items():
                    worst = float(np.square(stacked[:, a:b]).sum(axis=1).max(initial=0.0))
                    residual[name] = max(residual.get(name, 0.0), math.sqrt(worst))
        return active, residual

    def begin(self, phase) -> None:
        """``phase`` makes the rows from the next one on."""
        self.phases.append((phase, len(self.rows)))

    def record(self, phase, t: float, q, v, controls) -> tuple[list, list]:
        """Append the row of ``phase`` at ``(q, v, t)``; return the COM position and velocity.

        The COM comes from the phase's own data ([m], [m/s], as lists of x, y, z), or with a
        contact QP (``--limits``) from its answer at this state (the floating model's terms: the
        same point to rounding).
        """
        tau_requested, tau, a, grf = controls.tau_requested, controls.tau, controls.a, controls.grf
        qp = controls.qp
        if qp is not None:
            self._limits(phase, qp)
        if qp is not None and phase.exact:  # the contact QP's answer at this state: its COM too
            com, vcom = list(qp.com), list(qp.com_velocity)
        else:
            pin.centerOfMass(phase.model, phase.data, q, v)
            com, vcom = phase.com_position.tolist(), phase.com_velocity.tolist()
        row = [t, phase.name, *phase.coordinates(q, v, a, tau)]
        row += (com[0], com[2], vcom[0], vcom[2], *phase.ground(tau, tau_requested, grf))
        if self.scenario is not None:
            row += phase.contact_columns(q, controls)
        self.rows.append(row)
        return com, vcom

    def take_off(self, t: float, com, vcom) -> None:
        """The first take-off: its time [s], COM position [m] and velocity [m/s]."""
        if self.takeoff_time is None:
            self.takeoff_time = t
            self.takeoff_com_velocity = [vcom[0], vcom[2]]
            self.takeoff_com_z = com[2]

    def touch_down(self, t: float) -> None:
        """A touchdown at ``t`` [s] (the summary keeps the last)."""
        self.touchdown_time = t

    def mark(self, event: str, t: float, first: bool = False) -> None:
        """A scenario's event at ``t`` [s]: the summary keeps the last (the first if ``first``)."""
        if not (first and event in self.events):
            self.events[event] = t

    def finish(self, end) -> JumpSummary:
        """The summary of the run that ended with ``end``; marks the last row.

        The last row becomes ``rest`` when landed, ``fallen`` when fallen; a run cut at
        ``t_max`` (timed out) or that failed otherwise keeps its phase. A run that failed
        (:data:`sim.schema.FAILED`) ended at its last row, the state past the event: the
        statistics are of the rows before it (the physical part of the run), and that row is
        the summary's ``failing_row``, column by column, as it is in the CSV.
        """
        failed = end.status in FAILED
        stats = self._statistics(failed)
        active_limits, pushoff_residual = self._limit_statistics()
        last = self.rows[-1]
        if end.status == Status.LANDED:
            last[1] = Phase.REST
        elif end.status == Status.FALLEN:
            last[1] = Phase.FALLEN
        apex = stats.pop("apex_com_z")
        jump_height = None
        if self.takeoff_time is not None and apex > -math.inf:
            jump_height = apex - self.takeoff_com_z
        else:
            apex = None
        p = self.params
        missed, shortfall = target_missed(jump_height, self.requested)
        return JumpSummary(
            controller=self.controller,
            solver=self.solver,
            contact=self.contact,
            dt=p.integration.dt,
            mu=p.mu,
            parameters=_parameters(p, self.scenario),
            status=end.status,
            reason=end.reason,
            takeoff_time=self.takeoff_time,
            takeoff_com_velocity=self.takeoff_com_velocity,
            takeoff_com_z=self.takeoff_com_z,
            touchdown_time=self.touchdown_time,
            apex_com_z=apex,
            jump_height=jump_height,
            measured_jump_height=jump_height,
            requested_jump_height=self.requested,
            target_missed=missed,
            height_shortfall=shortfall,
            effort_limit=_per_joint(self.models.effort_limit),
            duration=last[0],
            steps=len(self.rows),
            **stats,
            limits=p.qp_limits.enabled,
            effort_scale=p.qp_limits.effort_scale,
            priorities=self.priorities,
            active_limits=active_limits,
            pushoff_max_task_residual=pushoff_residual,
            failing_row=dict(zip(self.columns, last, strict=True)) if failed else None,
            **(self.scenario.summary(self) if self.scenario is not None else {}),
            urdf=str(self.models.urdf_path),
            urdf_sha256=self.models.urdf_sha256,
        )

    def _statistics(self, failed: bool) -> dict:
        """Peaks and extremes over the rows before a failure, and whose acceleration is finite.

        That is every row but the last of a run that ``failed`` or ended on a non-finite
        acceleration. Torque peaks propagate NaN (as ``np.maximum``); the other extremes pass
        over NaN (as ``max``).
        """
        rows = self.rows
        counted = len(rows)
        if failed or not all(map(math.isfinite, rows[-1][_ACCELERATIONS])):
            counted -= 1
        tail = np.array([row[_TAIL:_END] for row in rows[:counted]], dtype=float)
        tail = tail.reshape(counted, len(COLUMNS) - _TAIL)
        contact = np.zeros(counted, dtype=bool)
        pushoff = np.zeros(counted, dtype=bool)
        toe_x = np.zeros(counted)
        stops = [start for _, start in self.phases[1:]] + [len(rows)]
        for (phase, start), stop in zip(self.phases, stops, strict=True):
            rows_of_phase = slice(start, min(stop, counted))
            contact[rows_of_phase] = bool(phase.contacts)
            if phase.pushoff:
                pushoff[rows_of_phase] = True
                toe_x[rows_of_phase] = phase.models.toe_x

        def column(name, mask):
            return tail[mask, _AT[name]]

        joint_torque = np.abs(tail[:, _JOINT_TORQUES])
        fz, fx = column("grf_z", contact), column("grf_x", contact)
        pulling = fz > 0
        toe = toe_x[pushoff]
        min_fz = float(np.fmin.reduce(fz, initial=math.inf))
        return dict(
            pushoff_max_abs_com_x=_largest(np.abs(column("com_x", pushoff) - toe)),
            pushoff_max_abs_tau_alpha=_largest(np.abs(column("tau_alpha", pushoff))),
            pushoff_max_abs_tau_alpha_required=_largest(
                np.abs(column("tau_alpha_required", pushoff))
            ),
            pushoff_max_abs_zmp_offset=_largest(np.abs(column("zmp_x", pushoff) - toe)),
            pushoff_peak_joint_torque=_per_joint(joint_torque[pushoff].max(axis=0, initial=0.0)),
            peak_joint_torque=_per_joint(joint_torque.max(axis=0, initial=0.0)),
            min_normal_force=min_fz if min_fz < math.inf else None,
            max_friction_ratio=_largest(np.abs(fx[pulling]) / fz[pulling]),
            apex_com_z=_largest(column("com_z", ~contact), -math.inf),
        )


def _parameters(p: JumpParameters, scenario: Scenario | None = None) -> dict:
    """``summary.json``'s parameters.

    The model error's only in a run that has one, a scenario's only in its runs.
    """
    flat = p.flat()
    if not p.model_error:
        for name in MODEL_ERROR_KEYS:
            del flat[name]
    used = set(scenario.parameter_keys) if scenario is not None else set()
    for name in SCENARIO_KEYS:
        if name not in used:
            del flat[name]
    return flat


def _largest(values: np.ndarray, initial: float = 0.0) -> float:
    return float(np.fmax.reduce(values, initial=initial))


def _per_joint(values: np.ndarray) -> dict[str, float]:
    return dict(zip(JOINT_NAMES, values.tolist(), strict=True))
