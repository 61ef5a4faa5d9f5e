"""The optimal push-off tracked by the whole-body controller, the limits as hard rows.

The optimum rides its constraints' edges (the friction cone, the efforts); replayed as it is in
the simulator (RK4 at 1 ms against the OCP's Euler at 4 ms), its ground force leaves the cone
within 0.13 s and the toe slips. So the simulator's push-off runs a contact QP
(:class:`wbc.ContactQPController` on the flight model, the toe held): one soft task, the
accelerations box-FDDP's control law gives at the state (its torques and feedback gains, through
Pinocchio's ABA), beside the efforts, a normal force >= 0 and friction as limits. Where no limit
binds the QP's answer is the control law's; where one does, the nearest acceleration within.
Where the QP has no answer (ProxSuite stopped at its iteration limit as the normal force reaches
zero at the take-off), the control law's own torques: the toe is leaving the ground.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import wbc
from wbc.tasks.base import Task, TaskRows

FRICTION_MARGIN = 1e-6
"""The tracking QP's friction limit is ``mu (1 - margin)``."""


class AccelerationTask(Task):
    """``q̈_i = a_i`` for some coordinates ``i`` of ``v``, ``a`` set at each tick.

    Args:
        indices: the coordinates (indices of ``v``).
        name: the task's name.
    """

    def __init__(self, indices, name: str = "acceleration"):
        self.indices = [int(i) for i in indices]
        self.dim = len(self.indices)
        self.name = name
        self.target = np.zeros(self.dim)
        self._A: np.ndarray | None = None

    def rows(self, state) -> TaskRows:
        """The selection rows and the accelerations asked."""
        nv = state.model.nv
        if self._A is None or self._A.shape[1] != nv:
            self._A = np.zeros((self.dim, nv))
            self._A[np.arange(self.dim), self.indices] = 1.0
        return TaskRows(self._A, self.target.copy())


def tracking_factory(optimum):
    """A controller factory for ``sim.simulate(controller=...)`` tracking ``optimum``."""

    def optimal(models, profile, params):
        stance, data = models.stance, models.stance.createData()
        task = AccelerationTask(range(2, 2 + stance.nv), name="optimal_qdd")
        contact = optimum.contact
        limits = [
            wbc.TorqueLimit(scale=optimum.effort_scale),
            wbc.NormalForceLimit("toe"),
            # inside the simulator's slip check (a ratio above mu), which a custom controller's
            # run makes without the limits runs' 1e-9: the QP meets its rows to its tolerance
            wbc.FrictionLimit("toe", optimum.mu * (1.0 - FRICTION_MARGIN)),
        ]
        toe = wbc.PointContact("foot", "toe", moment=contact == "ideal")
        qp = wbc.ContactQPController(models.flight, [toe], [wbc.TaskEntry(task, hard=False)],
                                     limits=limits)  # fmt: skip

        def control(q, v, t):
            tau = optimum.torque(q, v, t)
            task.target[:] = pin.aba(stance, data, q, v, tau)
            try:
                res = qp.solve(*wbc.stance_to_flight(models, q, v))
            except wbc.QPError:  # at the take-off (the normal force at 0): the law's own
                return task.target.copy(), tau
            return np.asarray(res.qdd[2:]), np.asarray(res.tau[2:])

        return control

    optimal.name = "optimal"
    return optimal
