"""The human foot's push-off: flat support and the weight shift, then the paper's toe phase."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import wbc

from ..hybrid import Context, End, Transition
from ..schema import Phase, Status
from ..toe.limit_controllers import PushOffLimitsController
from ..toe.phases import ToeStance
from .controllers import (
    WeightShift,
)
from .foot import PITCH
from .stance import HEEL_TOLERANCE, FlatStance, _HumanToe


class FlatPushOff(FlatStance):
    """The flat push-off: the weight shifted onto the forefoot until heel-off."""

    name = Phase.PUSH_OFF

    def __init__(self, context: Context, q0: np.ndarray):
        h = context.params.human
        controller = WeightShift(context.models, context.params, q0)
        super().__init__(context, context.body, controller)
        self.deadline = h.shift

    def settled(self, t: float, v, vcom: list) -> End | None:
        """No heel-off within ``human_shift``."""
        if t > self.deadline:
            return End(Status.FALLEN, f"no heel-off within human_shift = {self.deadline} s")
        return None

    def heel_off(self, q, v, t: float) -> Transition:
        """The map to the toe push-off: the same state, α = α̇ = 0 (no impact)."""
        context = self.context
        context.recorder.mark("heel_off", t, first=True)
        q4, v4 = np.concatenate(([0.0], q)), np.concatenate(([0.0], v))
        data = self.stance.createData()
        z = pin.centerOfMass(self.stance, data, q4)[2]
        return Transition("heel-off", q4, v4, t, {"z": float(z)})


class _ShiftedProfile:
    """A vertical profile started at ``t0`` [s] (its time is ``t - t0``)."""

    def __init__(self, profile, t0: float):
        self.profile, self.t0 = profile, t0
        self.duration = t0 + profile.duration

    def acceleration(self, t: float) -> float:
        return self.profile.acceleration(t - self.t0)


class HumanPushOff(_HumanToe, ToeStance):
    """The paper's toe push-off after heel-off, on its controller (``--limits``, physical).

    The vertical profile starts at heel-off, from the COM height there. One limit is added:
    the heel stays above the ground (:class:`wbc.CoordinateBarrier` on α >= 0): at heel-off
    the paper's tasks alone can ask for α̈ < 0, the heel pushing into the ground.
    """

    name = Phase.PUSH_OFF
    pushoff = True
    heel_tolerance = HEEL_TOLERANCE

    def __init__(self, context: Context, t0: float, z0: float):
        profile = _ShiftedProfile(context.params.profile(z0), t0)
        self.profile = profile
        h = context.params.human
        params = context.params.replace(kp_x=h.kp_x, kd_x=h.kd_x)
        heel_up = wbc.CoordinateBarrier(PITCH, 0.0, params.qp_limits.range_rate, "heel_up")
        controller = PushOffLimitsController(
            context.models,
            context.controller,
            profile,
            params,
            True,
            context.priorities,
            extra_limits=[heel_up],
        )
        super().__init__(context, context.body, controller)
        self.deadline = profile.duration + 0.2

    def settled(self, t: float, v, vcom: list) -> End | None:
        """No take-off within 0.2 s after the profile."""
        if t > self.deadline:
            return End(Status.FALLEN, "no take-off within 0.2 s after the push-off")
        return None
