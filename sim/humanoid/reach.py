"""How high a humanoid can jump: the take-off's COM rise, the largest reachable, the aim.

The COM's rise in flight is ballistic: apex minus the take-off's COM height is ``ż² / 2g``, ż
the COM's vertical velocity at take-off. A push-off alone (:func:`simulate_jump` ``until =
"flight"``) gives it, so these functions never simulate a flight. The profile's height asked
and the rise reached differ where the limits bind (talos: its knees' velocity limit, 7 rad/s).
"""

from __future__ import annotations

import inspect
import math

import pinocchio as pin

from sim.exceptions import InvalidParameter
from sim.profiles import max_jump_height
from wbc.exceptions import InvalidInput
from wbc.robot import GRAVITY

from .jump import CROUCH, simulate_jump
from .robots import HUMANOIDS, load_humanoid

TOLERANCE = 2e-4
"""The aim's tolerance on the rise [m]."""
PEAK_EVALUATIONS = 4
"""Push-offs the aim spends around the highest rise it found when no height reached the rise
sought (:func:`_peak`): the refusal names the largest, or the peak reaches it after all."""
PATIENCE = 2
"""Heights asked in a row whose rise does not grow, past which the aim stops looking higher.

The rise is not monotonic in the height asked to the millimetre: where a sole's force falls
to zero a few steps before the profile's end, the body rises on the ground without force
before it takes off, and the rise (from the take-off's COM height) is that much smaller. g1:
0.093 m asked 0.153, 0.088 asked 0.168, 0.098 asked 0.170."""


def take_off_rise(robot: str, asked: float, **options) -> float:
    """The COM rise [m] the push-off asked for ``asked`` gives (0 if it does not take off)."""
    run = simulate_jump(robot, asked, until="flight", **options)
    if run.status != "stopped":
        return 0.0
    q, v, _ = run.end_state
    model = run.humanoid.model
    data = model.createData()
    pin.centerOfMass(model, data, q, v)
    vz = float(data.vcom[0][2])
    return vz * vz / (2.0 * GRAVITY) if vz > 0.0 else 0.0


def _profile_limit(robot: str) -> float:
    """The largest height the push-off profile can ask with the robot's crouch [m]."""
    depth, below = CROUCH.get(robot, (0.12, 0.0))
    # the longest push-off reaching h is _pushoff_time's; shorter ones reach higher: the
    # profile's own bound is at its shortest, 0.05 s
    return max_jump_height(0.05, depth - below) * 0.99


def largest_reachable_jump(robot: str, samples: int = 6) -> tuple[float, float]:
    """``(rise, asked)``: the largest COM rise [m] found, and the height asked for it.

    ``samples`` push-offs asked for heights spread up to 0.5 m (or the profile's own bound).
    """
    top = min(0.5, _profile_limit(robot))
    best = (0.0, 0.0)
    for i in range(1, samples + 1):
        asked = top * i / samples
        try:
            rise = take_off_rise(robot, asked)
        except InvalidParameter:
            continue
        best = max(best, (rise, asked))
    return best


def _peak(f, seen: dict, evaluations: int = PEAK_EVALUATIONS) -> tuple[float, float]:
    """``(f, asked)`` at the largest ``f`` found: a golden-section search around the best seen.

    ``seen`` maps the heights asked so far to their ``f``; the search runs between the best's
    neighbours (half its height below it if it is the lowest), ``evaluations`` more of ``f``.
    """
    xs = sorted(seen)
    i = max(range(len(xs)), key=lambda k: seen[xs[k]])
    a = xs[i - 1] if i > 0 else xs[i] / 2.0
    b = xs[i + 1] if i + 1 < len(xs) else xs[i]
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - ratio * (b - a), a + ratio * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(evaluations - 2):
        if fc >= fd:  # the peak in [a, d]
            b, d, fd = d, c, fc
            c = b - ratio * (b - a)
            fc = f(c)
        else:  # in [c, b]
            a, c, fc = c, d, fd
            d = a + ratio * (b - a)
            fd = f(d)
    asked = max(seen, key=lambda x: seen[x])
    return seen[asked], asked


def aim(robot: str, rise: float, iterations: int = 10) -> float:
    """The height to ask the push-off for so that the COM rises ``rise`` [m].

    The height asked grows until the rise passes ``rise`` (a bracket; the search gives up after
    :data:`PATIENCE` heights in a row that did not raise it), then regula falsi (Illinois)
    within it, to :data:`TOLERANCE`. Where no height reached it, a golden-section search
    around the highest rise found (:data:`PEAK_EVALUATIONS` push-offs) finds the largest: it
    brackets the rise after all, or the refusal names it.

    Raises:
        InvalidParameter: ``rise`` is not a positive height, or is above what the push-off
            reaches (the largest found is named).
    """
    load_humanoid(robot)  # an unknown robot: its own error first
    if isinstance(rise, bool) or not isinstance(rise, int | float) or not rise > 0.0:
        raise InvalidParameter("jump_height", rise, "a COM rise > 0 [m]")

    seen: dict[float, float] = {}  # height asked -> rise minus the rise sought

    def f(asked: float) -> float:
        try:
            seen[asked] = take_off_rise(robot, asked) - rise
        except InvalidParameter:  # above the profile's own bound
            seen[asked] = -math.inf
        return seen[asked]

    lo, f_lo = rise, take_off_rise(robot, rise) - rise  # the profile's own bound: its error
    seen[lo] = f_lo
    best = (f_lo, lo)
    if abs(f_lo) <= TOLERANCE:
        return lo
    hi, f_hi = None, None
    if f_lo > 0.0:  # the push-off overshoots: a lower height asked
        hi, f_hi = lo, f_lo
        lo, f_lo = 0.0, -rise
    else:
        misses = 0
        for _ in range(iterations):
            step = lo * min(2.0, max(1.1, (rise / (rise + f_lo)) if f_lo > -rise else 2.0))
            f_step = f(step)
            if f_step == -math.inf:
                break  # above the profile's own bound
            if f_step >= 0.0:
                hi, f_hi = step, f_step
                break
            if f_step <= best[0] + TOLERANCE / 10:
                misses += 1  # the rise did not grow with the height asked
                if misses > PATIENCE:
                    break  # the limits bind
            else:
                best, misses = (f_step, step), 0
            lo, f_lo = step, f_step
    if hi is None:  # no height that reaches it on the way up: look around the highest rise
        best = _peak(f, seen)
        if best[0] >= 0.0:
            hi, f_hi = best[1], best[0]
            lo, f_lo = rise, seen[rise]  # below the peak's height: a sign change between
    if hi is None or f_hi is None:  # (set together: both None or neither)
        raise InvalidParameter(
            "jump_height",
            rise,
            f"a COM rise {robot} reaches: at most about {rise + best[0]:.3f} m found (asked "
            f"{best[1]:.3f} m of the push-off profile); its limits bind above",
        )
    side = 0
    for _ in range(iterations):
        mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        f_mid = f(mid)
        if abs(f_mid) <= TOLERANCE:
            return mid
        if f_mid > 0.0:
            hi, f_hi = mid, f_mid
            if side == 1:
                f_lo /= 2.0
            side = 1
        else:
            lo, f_lo = mid, f_mid
            if side == -1:
                f_hi /= 2.0
            side = -1
    return mid


def humanoid_jump(robot: str, jump_height: float = 0.05, t_max: float = 5.0):
    """``robot``'s whole jump whose COM rises ``jump_height`` [m]: :func:`aim`, then the jump.

    What ``jumper simulate --robot R --jump-height H`` runs; the run's ``requested_rise`` is
    ``jump_height`` (its ``jump_height`` the profile's height asked).

    Raises:
        InvalidParameter: a rise above what the push-off reaches (the largest named).
    """
    asked = aim(robot, jump_height)
    run = simulate_jump(robot, asked, t_max=t_max)
    run.requested_rise = jump_height
    return run


def humanoid_simulate(robot, simulate, given: dict, overrides: dict):
    """``sim.simulate(robot=...)``: :func:`humanoid_jump`, from ``jump_height`` and ``t_max``.

    ``given``: ``simulate``'s arguments, each of which must be its default (a humanoid's jump
    has its own soles, controller and limits); ``overrides``: ``jump_height`` and ``t_max``.

    Raises:
        InvalidInput: an unknown robot, another argument than its default, another override.
    """
    if robot not in HUMANOIDS:
        raise InvalidInput("robot", robot, f"jumper or one of {', '.join(sorted(HUMANOIDS))}")
    defaults = inspect.signature(simulate).parameters
    for name, value in given.items():
        if name in defaults and name not in ("robot", "overrides") and value is not None:
            if value != defaults[name].default:
                raise InvalidInput(name, value, f"its default with robot {robot!r}")
    for name in overrides:
        if name not in ("jump_height", "t_max"):
            raise InvalidInput(name, overrides[name], f"jump_height or t_max with robot {robot!r}")
    return humanoid_jump(robot, **overrides)


__all__ = ["aim", "humanoid_jump", "humanoid_simulate", "largest_reachable_jump", "take_off_rise"]
