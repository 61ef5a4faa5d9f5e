"""The hybrid simulation's seam: a phase is a model, a controller, a step, events, a next phase.

A :class:`HybridPhase` runs its own steps (:meth:`HybridPhase.run`) until one of its events
ends it: it then returns a :class:`~sim.scenario.Transition` (the event, the state the next
phase starts from, the event located inside the step) or an :class:`End` (the jump's status
and reason). The scenario's graph (:class:`sim.scenario.Scenario`) names the next phase; the
simulator only chains them (:meth:`sim.simulator.Simulator.run`). A phase declares its contact
set (:attr:`HybridPhase.contacts`: the named points on the ground, none in flight) and
implements four things:

- :meth:`~HybridPhase.evaluate` — the controls at a state: commanded and applied torques, the
  actual acceleration, the ground force (``None`` without contact);
- :meth:`~HybridPhase.coordinates` and :meth:`~HybridPhase.ground` — its state and its contact
  quantities in the columns of :mod:`sim.schema`, for the recorder;
- :meth:`~HybridPhase.check` — why it cannot go on at a state (fallen, slipped, a joint out
  of its range, at rest);
- :meth:`~HybridPhase.event` — whether the step just taken crossed an event, and if so the
  map to the next phase (:meth:`~HybridPhase.locate` finds the crossing by bisection).

A new phase (a flat-foot push-off, heel-off, a heel strike) or a new contact set is one new
subclass and a node of a scenario's graph, the events of the phases before it edges to it.
"""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, NamedTuple

import numpy as np

from wbc.exceptions import QPError

from .integrator import RK4
from .scenario import Transition
from .schema import Phase, Status, failed_solve, failed_status

if TYPE_CHECKING:
    import pinocchio as pin

    from wbc.robot import JumperModels

    from .model_error import SensorNoise
    from .parameters import JumpParameters
    from .profiles import VerticalProfile
    from .recorder import Recorder

BISECTION_STEPS = 48
"""Bisection steps that locate an event inside a control step (dt / 2^48: below rounding)."""


@dataclass(frozen=True)
class Context:
    """What every phase of one run shares.

    Attributes:
        models: the jumper's models at the start (the toe at ``models.toe_x``).
        params: the run's parameters.
        controller: push-off controller kind ("com", "zmp", "com-zmp").
        solver: "closed-form" or "qp".
        physical: contact mode "physical" (passive toe hinge, Coulomb friction μ).
        profile: the push-off's vertical COM profile.
        recorder: the run's rows and summary statistics.
        priorities: the limits QP's stack, "hard-soft", "strict" or "weighted" (``--limits``).
        plant: the simulated body's models (:mod:`sim.model_error`); None: ``models`` itself.
        noise: the joint sensors' noise the controllers read through; None: exact sensors.
        factory: your own push-off controller's factory (:mod:`sim.custom`); None: the paper's
            ``controller``.
    """

    models: JumperModels
    params: JumpParameters
    controller: str
    solver: str
    physical: bool
    profile: VerticalProfile
    recorder: Recorder
    priorities: str = "hard-soft"
    plant: JumperModels | None = None
    noise: SensorNoise | None = None
    factory: object = None

    @property
    def exact(self) -> bool:
        """The controllers' model is the plant and they read the state as it is."""
        return self.plant is None and self.noise is None

    @property
    def body(self) -> JumperModels:
        """The models the simulator integrates: the plant's (the controllers' when exact)."""
        return self.models if self.plant is None else self.plant


class Controls(NamedTuple):
    """The controls at one state, as :meth:`HybridPhase.evaluate` returns them."""

    qdd: np.ndarray
    """The controller's joint accelerations [rad/s^2, m/s^2]."""
    tau_requested: np.ndarray
    """The controller's Eq. 18 torques [N m]."""
    tau: np.ndarray
    """The torques applied (the request, with a passive toe's torque withheld) [N m]."""
    a: np.ndarray
    """The actual acceleration under ``tau`` (forward dynamics)."""
    grf: np.ndarray | None
    """The ground's force at the contact, world (x, z) [N]; None without contact."""
    qp: object = None
    """The controller's QP answer where it has one with limits (a :class:`wbc.ContactQPResult`:
    active limits, task residuals), for the recorder; None otherwise."""

    @property
    def stance_grf(self) -> np.ndarray:
        """:attr:`grf` of a step in contact (a stance phase's: it always has one)."""
        if self.grf is None:
            raise RuntimeError("a step without contact has no ground force")
        return self.grf


class End(NamedTuple):
    """The jump ended: how, and why."""

    status: Status
    reason: str


RANGE_TOLERANCE = 1e-9
"""A joint is out of its URDF range when past it by more than this [rad]."""


class JointRanges:
    """The bounded joints of a model: the first one a state has past its range, if any.

    Every phase checks its rows with it (:meth:`HybridPhase.out_of_range`): a run in which a
    joint leaves its range ends there as ``range_exceeded``, whatever its phase.
    """

    def __init__(self, model: pin.Model):
        self.joints = []
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.nq != 1:
                continue
            lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
            if -1e10 < lo or hi < 1e10:  # a bounded joint (Pinocchio: +-max float when none)
                self.joints.append((model.names[j], joint.idx_q, float(lo), float(hi)))

    def exceeded(self, q, t: float) -> End | None:
        """``range_exceeded`` at ``q`` and time ``t`` [s], naming the joint; else None."""
        for name, i, lo, hi in self.joints:
            value = float(q[i])
            if not lo - RANGE_TOLERANCE <= value <= hi + RANGE_TOLERANCE:
                return End(
                    Status.RANGE_EXCEEDED,
                    f"{name} at {value:.4f} rad at t = {t:.4f} s, outside its range [{lo}, {hi}]",
                )
        return None


class HybridPhase(abc.ABC):
    """One phase: its model and data, controller, RK4 step, events and map to the next phase.

    Args:
        context: the run's shared :class:`Context`.
        models: the jumper's models in this phase (in stance, the toe at its contact point):
            the plant's (:attr:`Context.body`).
        model: the Pinocchio model this phase integrates (stance or flight), the plant's.
        controller: called as ``controller(q, v, t) -> (q̈, τ)``; with sensor noise it reads
            the state through :class:`~sim.model_error.Measured`.
        substeps: RK4 steps per control step.

    Attributes:
        exact: the controller's model is the plant and it reads the exact state
            (:attr:`Context.exact`): its own q̈ and ground force may stand for the plant's.
    """

    name: ClassVar[Phase]
    """The ``phase`` column of this phase's rows."""
    contacts: ClassVar[tuple[str, ...]] = ()
    """The contact set: named points on the ground (none: airborne)."""
    pushoff: ClassVar[bool] = False
    """Rows that count for the summary's ``pushoff_*`` statistics (a push-off phase)."""

    def __init__(
        self,
        context: Context,
        models: JumperModels,
        model: pin.Model,
        controller,
        substeps: int,
    ):
        self.context = context
        self.models = models
        self.model = model
        self.data = model.createData()
        self.exact = context.exact
        if context.noise is not None:
            from .model_error import Measured

            controller = Measured(controller, context.noise)
        self.controller = controller
        self.integrator = RK4(model, substeps)
        self.step = self.integrator.step
        self.zero_v = np.zeros(model.nv)  # a · 0 is NaN iff a has a NaN or an infinity
        self.ranges = JointRanges(model)
        # bound once: Pinocchio overwrites these in place
        self.com_position = self.data.com[0]
        self.com_velocity = self.data.vcom[0]

    # -- what a phase implements ------------------------------------------------------------
    @abc.abstractmethod
    def evaluate(self, q, v, t: float) -> Controls:
        """The controls at the state ``(q, v)`` and time ``t`` [s]."""

    @abc.abstractmethod
    def coordinates(self, q, v, a, tau) -> list[float]:
        """The state in the schema's flight coordinates: ``q_xF ... a_delta, tau_alpha ...``."""

    @abc.abstractmethod
    def ground(self, tau, tau_requested, grf) -> tuple[float, float, float, float]:
        """``(zmp_x, grf_x, grf_z, tau_alpha_required)`` of the schema for these controls."""

    def check(self, t: float, q, v, com: list, vcom: list, controls: Controls) -> End | None:
        """Why the jump cannot go on at this state (an :class:`End`), or None.

        By default a joint out of its range (:meth:`out_of_range`); a phase that checks more
        calls it among its own checks.
        """
        return self.out_of_range(q, t)

    def out_of_range(self, q, t: float) -> End | None:
        """``range_exceeded`` where a joint of this phase's model is past its URDF range."""
        return self.ranges.exceeded(q, t)

    @abc.abstractmethod
    def event(self, q, v, t: float, tau, q_next, t_next: float, controls_next: Controls):
        """Whether the step from ``(q, v, t)`` under ``tau`` to ``(q_next, t_next)`` ends here.

        Returns None to go on, else where the phase ends (a :class:`Transition` or an
        :class:`End`), the event located inside the step (:meth:`locate`).
        """

    # -- what every phase does --------------------------------------------------------------
    def run(self, q, v, t: float, steps: int) -> Transition | End:
        """Record a row per control step and integrate, for at most ``steps`` steps.

        The controls at the state a step reaches are computed once: the event check reads
        them, and the next row and step reuse them.
        """
        p = self.context.params
        dt, t_max, zero_v = p.integration.dt, p.t_max, self.zero_v
        recorder = self.context.recorder
        recorder.begin(self)
        record = recorder.record
        evaluate, check, step, event = self.evaluate, self.check, self.step, self.event
        try:
            controls = evaluate(q, v, t)
        except QPError as exc:
            return _infeasible(t, exc)
        for _ in range(steps):
            tau, a = controls.tau, controls.a
            com, vcom = record(self, t, q, v, controls)
            if not math.isfinite(a.dot(zero_v)):
                return End(Status.SOLVER_FAILED, f"non-finite acceleration at t = {t:.4f} s")
            end = check(t, q, v, com, vcom, controls)
            if end is not None:
                return end
            if t >= t_max:
                return End(Status.TIMED_OUT, f"not at rest after t_max = {t_max} s")
            q_next, v_next = step(q, v, tau, dt, a)
            t_next = t + dt
            try:
                controls_next = evaluate(q_next, v_next, t_next)
            except QPError as exc:
                return _infeasible(t_next, exc)
            try:  # an event located by bisection evaluates states inside the step
                outcome = event(q, v, t, tau, q_next, t_next, controls_next)
            except QPError as exc:
                return _infeasible(t_next, exc)
            if outcome is not None:
                return outcome
            q, v, t, controls = q_next, v_next, t_next, controls_next
        return End(Status.TIMED_OUT, "step limit reached")

    def locate(self, q, v, tau, t: float, crossing) -> tuple[np.ndarray, np.ndarray, float]:
        """The state where ``crossing(q, v, t)`` reaches zero inside the step, by bisection.

        ``crossing`` is positive at the step's start ``(q, v, t)`` and not at its end (one
        control step under ``tau``); returns the state at the smallest bisected time where it
        is not positive.
        """
        dt = self.context.params.integration.dt
        lo, hi = 0.0, 1.0
        for _ in range(BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            qm, vm = self.step(q, v, tau, mid * dt)
            if crossing(qm, vm, t + mid * dt) > 0.0:
                lo = mid
            else:
                hi = mid
        qe, ve = self.step(q, v, tau, hi * dt)
        return qe, ve, t + hi * dt


def _infeasible(t: float, exc: QPError) -> End:
    """The end of a run whose controller's QP has no answer (limits that cannot be met)."""
    return End(failed_status(exc), failed_solve(exc, f"at t = {t:.4f} s"))
