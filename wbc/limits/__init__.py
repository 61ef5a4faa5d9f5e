"""Limits: inequality rows ``l <= C q̈ <= u`` beside the tasks (as pink and mink separate them)."""

from .base import Limit, LimitRows
from .joint_acceleration import JointAccelerationLimit

__all__ = ["JointAccelerationLimit", "Limit", "LimitRows"]
