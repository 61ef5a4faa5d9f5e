"""The highest squat jump the jumper's body can make: an optimal-control push-off.

:func:`optimal_push_off` solves the push-off from the paper's crouch at rest that maximizes the
COM's apex within the efforts (times ``effort_scale``), the joint ranges and velocity limits, a
ground that only pushes and friction, without a countermovement (a squat jump), on Crocoddyl's
box-FDDP with Pinocchio's analytical derivatives (:mod:`sim.optimal.model` says why Crocoddyl
only solves). :meth:`OptimalPushOff.simulate` replays it in the hybrid simulator.
"""

from .solve import OptimalPushOff, optimal_push_off

__all__ = ["OptimalPushOff", "optimal_push_off"]
