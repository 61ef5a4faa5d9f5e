"""Limits: inequality rows ``l <= C x <= u`` beside the tasks (as pink and mink separate them).

Over the accelerations (:class:`JointAccelerationLimit`, :class:`JointRangeLimit`) on any
state; over ``x = (q̈, f)`` of the inverse-dynamics QP (:class:`TorqueLimit`,
:class:`NormalForceLimit`, :class:`FrictionLimit`, :class:`CopLimit`,
:class:`SurfaceWrenchLimit`) on a
:class:`~wbc.contacts.ContactState`.
"""

from .base import Limit, LimitRows
from .contact import (
    CopLimit,
    ForceRampLimit,
    FrictionLimit,
    NormalForceLimit,
    SurfaceWrenchLimit,
)
from .dynamics import CoordinateBarrier, JointRangeLimit, TorqueLimit
from .joint_acceleration import JointAccelerationLimit

__all__ = [
    "CoordinateBarrier",
    "CopLimit",
    "ForceRampLimit",
    "FrictionLimit",
    "JointAccelerationLimit",
    "JointRangeLimit",
    "Limit",
    "LimitRows",
    "NormalForceLimit",
    "SurfaceWrenchLimit",
    "TorqueLimit",
]
