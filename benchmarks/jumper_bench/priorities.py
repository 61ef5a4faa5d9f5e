"""Strict priorities: the four-level stance stack against the single weighted QP, same states.

``hqp_step_us``: the push-off controller of ``--limits --priorities strict`` (the limits,
balance, the COM height, the coupling: :func:`sim.toe.limit_controllers.stance_stack`) at the
push-off states; ``hqp_weighted_step_us``: ``--priorities weighted`` (one level) at the same
states. Both at the efforts x :data:`HQP_EFFORT_SCALE`, where some states bind a torque (the
strict stack then solves its levels, in the engine) and the others not (its shortcut: the
engine's one KKT solve).
``hqp_reference_step_us``: the strict stack on the Python reference (``tests/reference``,
:func:`tests.reference.on_reference`) at the same states.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

import wbc
from sim.parameters import JumpParameters
from sim.simulator import initial_crouch
from sim.toe.limit_controllers import PushOffLimitsController

from .peers import _per_state_us
from .timing import reference, stats

HQP_EFFORT_SCALE = 0.6
"""The efforts' scale of the comparison (the issue's experiment)."""


def hqp(models, states, repeats: int) -> dict:
    """Per-state µs of the strict four-level stack and of the weighted one (three samples each,
    interleaved; and the strict one on the Python reference), and at how many states a limit
    binds (where the strict stack solves its levels one by one)."""
    p = JumpParameters(limits=True, effort_scale=HQP_EFFORT_SCALE)
    data = models.stance.createData()
    q0 = initial_crouch(models, p.push_off.crouch)
    profile = p.profile(pin.centerOfMass(models.stance, data, q0)[2])

    def make(priorities):
        return PushOffLimitsController(models, "com-zmp", profile, p, False, priorities)

    strict, weighted, on_ref = make("strict"), make("weighted"), make("strict")
    reference().on_reference(on_ref.qp)
    kept, binding = [], 0
    for q, v, t in states:  # the states where the limits can be met at all (both stacks answer)
        try:
            weighted(q, v, t)
            strict(q, v, t)
        except wbc.LimitsInfeasible:
            continue
        kept.append((q, v, t))
        binding += sum(strict.last.active_limits.values()) > 0
    states = kept
    s_samples, w_samples, r_samples = [], [], []
    for _ in range(3):
        s_samples.append(_per_state_us(strict, states, repeats))
        w_samples.append(_per_state_us(weighted, states, repeats))
        r_samples.append(_per_state_us(on_ref, states, repeats))
    s, w = stats(s_samples)["median"], stats(w_samples)["median"]
    gap = max(
        float(np.abs(strict(q, v, t)[0] - weighted(q, v, t)[0]).max()) for q, v, t in states[:5]
    )
    return {
        "hqp_step_us": s,
        "hqp_weighted_step_us": w,
        "hqp_ratio": s / w,
        "hqp_effort_scale": HQP_EFFORT_SCALE,
        "hqp_states": len(states),  # of those given: the others, the limits cannot be met
        "hqp_binding_states": binding,
        "hqp_reference_step_us": stats(r_samples)["median"],
        "hqp_max_abs_qdd_difference_to_reference": max(
            float(np.abs(strict(q, v, t)[0] - on_ref(q, v, t)[0]).max()) for q, v, t in states[:5]
        ),
        "hqp_max_abs_qdd_difference_to_weighted": gap,
    }
