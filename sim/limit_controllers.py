"""Deprecated: moved to :mod:`sim.toe.limit_controllers` (the paper's toe jump, ``sim/toe/``)."""

from wbc._deprecated import moved_module

__getattr__ = moved_module(__name__, "sim.toe.limit_controllers")
