"""The paper's toe jump: a planar four-segment body pushing off from its toe.

:mod:`~sim.toe.controllers` holds the stacks of each phase (the push-off's Eq. 11, 14 and 17,
the flight's joint PD, the landing), :mod:`~sim.toe.limit_controllers` the same stacks on the
contact QP (``--limits``), and :mod:`~sim.toe.phases` the phases that run them on the phase
machinery (:mod:`sim.hybrid`): push-off, flight, landing. The human foot (:mod:`sim.human`)
builds on its toe stance; the humanoids (:mod:`sim.humanoid`) have phases of their own.
"""
