"""The controllers of each phase, built once per run: push-off (Eq. 11, 14, 17), flight, landing.

Each controller is built from :mod:`wbc` tasks and solved either with the paper's closed forms
or with the ProxSuite QP (``solver``); both give the same accelerations.
"""

from __future__ import annotations

from typing import cast

import numpy as np
import pinocchio as pin

import wbc
from wbc.robot import JumperModels

from ..exceptions import UnknownChoice
from ..profiles import VerticalProfile

CONTROLLERS = ("com", "zmp", "com-zmp")
SOLVERS = ("closed-form", "qp")
CONTACTS = ("ideal", "physical")


def check_choice(name: str, value: str, choices) -> str:
    """Return ``value`` if it is one of ``choices``, else raise :class:`UnknownChoice`."""
    if value not in choices:
        raise UnknownChoice(name, value, choices)
    return value


class PushOffController:
    """One of the paper's three push-off controllers on the stance model.

    COM x reference: x_F (feed-forward ẍ = 0 plus optional PD ``kp_x``, ``kd_x``); COM z:
    the profile's acceleration; ZMP reference: F. Returns q̈ and the Eq. 18 torques.
    """

    def __init__(
        self,
        models: JumperModels,
        controller: str,
        solver: str,
        profile: VerticalProfile,
        c1: float,
        c2: float,
        C1: float,
        kp_x: float = 0.0,
        kd_x: float = 0.0,
    ):
        self.controller = check_choice("controller", controller, CONTROLLERS)
        self.solver = check_choice("solver", solver, SOLVERS)
        self.models = models
        self.profile = profile
        self.c1, self.c2, self.C1 = float(c1), float(c2), float(C1)
        self.state = wbc.RobotState(models.stance)
        self.com_x = wbc.ComTask("x", 0.0, position=models.toe_x, velocity=0.0, kp=kp_x, kd=kd_x)
        self.com_z = wbc.ComTask("z", 0.0)
        self.zmp = wbc.ZmpTask(point=models.toe_x)
        self.qp: wbc.QPController | None = None
        if solver == "qp":
            tasks: list[wbc.Task]
            if controller == "com":
                tasks, reg = [self.com_x, self.com_z], [wbc.CouplingTask.eq9(c1, c2)]
            elif controller == "zmp":
                tasks, reg = [self.com_z, self.zmp], [wbc.CouplingTask.eq9(c1, c2)]
            else:
                tasks, reg = [self.com_x, self.com_z, self.zmp], [wbc.CouplingTask.eq15(C1)]
            self.qp = wbc.QPController(models.stance, tasks, reg)
        self._compiled = self.qp is not None  # the engine's terms: no Python state update

    @classmethod
    def from_parameters(
        cls,
        models: JumperModels,
        controller: str,
        solver: str,
        profile: VerticalProfile,
        params,
    ) -> PushOffController:
        """The push-off controller with the constants of a :class:`~sim.JumpParameters`."""
        p = params.push_off
        return cls(models, controller, solver, profile, p.c1, p.c2, p.C1, p.kp_x, p.kd_x)

    def __call__(self, q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(q̈, τ)`` at the stance state ``(q, v)`` and time t [s]."""
        if self._compiled:  # the terms are computed in C++: no Python state update
            self.com_z.set_reference(self.profile.acceleration(t))
            res = cast(wbc.QPController, self.qp).solve(q, v)  # _compiled: the QP is set
            return res.qdd, res.tau
        state = self.state.update(q, v)
        self.com_z.set_reference(self.profile.acceleration(t))
        if self.qp is not None:
            res = self.qp.solve_state(state)
            return res.qdd, res.tau
        xdd = self.com_x.desired_acceleration(state)
        zdd = self.com_z.acceleration
        if self.controller == "com":
            qdd = wbc.paper.com_control(state, self.c1, self.c2, xdd, zdd).qdd
        elif self.controller == "zmp":
            qdd = wbc.paper.zmp_control(state, self.c1, self.c2, zdd, self.zmp.point).qdd
        else:
            qdd = wbc.paper.com_zmp_control(state, self.C1, xdd, zdd, self.zmp.point).qdd
        return qdd, state.mass_matrix @ qdd + state.bias


class FlightController:
    """Flight: joints brought to rest and to a landing posture, inside their ranges.

    Joint accelerations ``q̈_j = kp (q_land - q_j) - kd q̇_j``, each kept within
    :class:`wbc.JointRangeLimit`'s barrier at ``range_rate`` (the URDF's range and velocity
    limit: a joint that leaves the take-off moving fast towards its stop is slowed before it;
    in the air the joints' accelerations are free, so the clamp is the QP's answer). The base
    accelerations follow from the unactuated rows (gravity only), and the joint torques from
    the floating-base inverse dynamics: one call of the engine
    (``wbc._core.Dynamics.flight_controls``).

    Args:
        models: the jumper's models (its flight model).
        landing_posture: the joints' target [rad].
        kp, kd: the joint PD gains [1/s^2], [1/s].
        range_rate: the barrier's rate [1/s] (``limit_range_rate``); 0: no barrier.
    """

    def __init__(
        self,
        models: JumperModels,
        landing_posture: np.ndarray,
        kp: float,
        kd: float,
        range_rate: float = 0.0,
    ):
        self.model = models.flight
        self.landing_posture = np.asarray(landing_posture, dtype=float)
        self.kp, self.kd = float(kp), float(kd)
        self.range_rate = float(range_rate)
        # the joints' ranges and velocity limits as wbc.JointRangeLimit aims at them (the URDF's,
        # RANGE_INSET inside)
        inset = wbc.limits.dynamics.RANGE_INSET
        vmax = np.asarray(self.model.velocityLimit, dtype=float)[3:].copy()
        self._ranges = (models.lower_limit + inset, models.upper_limit - inset, vmax)
        self._dynamics = wbc._compiled.dynamics(self.model)

    def __call__(self, q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(q̈, τ)`` with τ = (0, 0, 0, τ_ankle, τ_knee, τ_hip)."""
        try:
            return self._dynamics.flight_controls(
                q, v, self.landing_posture, self.kp, self.kd, 3, self.range_rate, *self._ranges
            )
        except ValueError:  # wbc._core.BadState: a wrong shape or a non-finite state
            pass
        model = self.model
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        if q.shape != (model.nq,) or v.shape != (model.nv,):
            expected = f"q ({model.nq},) and v ({model.nv},)"
            raise wbc.InvalidInput("flight state", (q.shape, v.shape), expected) from None
        nan = np.full(model.nv, np.nan)  # a non-finite state: the simulator stops on it
        return nan, nan.copy()


class LandingController:
    """Landing on the toe: ZMP at F and COM x regulated (both hard), COM brought to rest.

    The ZMP task at F is hard, so the toe needs no torque (the same in ideal and physical
    modes). With the ZMP pinned at the toe the body is an inverted pendulum about F: the COM x
    acceleration is the balance input, with feedback on the COM offset, its velocity and the
    centroidal angular momentum ``L_G,y``::

        ẍ_des = -kp (c_x - x_F) - kd ċ_x + kl L_G,y / (m c_z)

    (``ṗ = (g / c_z) e`` for ``p = ċ_x + L_G,y / (m c_z)`` makes the closed loop cubic,
    ``s^3 + (kd + kl) s^2 + kp s - kl g / c_z``; Routh: stable for ``kl < 0`` and
    ``(kd + kl) kp > -kl g / c_z``.) Soft tasks: COM z PD towards ``com_z_rest`` and a joint
    posture PD towards the rest posture, which damps the remaining motion. Solved with the QP
    (``solver="qp"``) or with the same equality-constrained least squares by its KKT system
    (``solver="closed-form"``); the two agree to solver precision.
    """

    def __init__(
        self,
        models: JumperModels,
        solver: str,
        rest_posture: np.ndarray,
        com_z_rest: float,
        kp_x: float,
        kd_x: float,
        kl_x: float,
        kp_z: float,
        kd_z: float,
        kp_posture: float,
        kd_posture: float,
        posture_weight: float,
    ):
        self.models = models
        self.state = wbc.RobotState(models.stance)
        self.mass = self.state.mass
        self.zmp = wbc.ZmpTask(point=models.toe_x)
        self.kp_x, self.kd_x, self.kl_x = float(kp_x), float(kd_x), float(kl_x)
        self.com_x = wbc.ComTask("x", 0.0)
        self.com_z = wbc.ComTask("z", 0.0, position=com_z_rest, kp=kp_z, kd=kd_z)
        ref = dict(zip(wbc.robot.JOINT_NAMES, map(float, rest_posture), strict=True))
        self.posture = wbc.PostureTask(ref, kp=kp_posture, kd=kd_posture)
        self.entries = [
            wbc.TaskEntry(self.zmp, hard=True),
            wbc.TaskEntry(self.com_x, hard=True),
            wbc.TaskEntry(self.com_z, hard=False, weight=1.0),
            wbc.TaskEntry(self.posture, hard=False, weight=posture_weight),
        ]
        self.qp: wbc.QPController | None = None
        if solver == "qp":
            self.qp = wbc.QPController(models.stance, self.entries)
        self._compiled = self.qp is not None  # the engine's terms: no Python state update

    @classmethod
    def from_parameters(
        cls, models: JumperModels, solver: str, params, com_z_rest: float
    ) -> LandingController:
        """The landing controller with the gains of a :class:`~sim.JumpParameters`.

        The rest posture is the crouch; ``com_z_rest`` the COM height to come to rest at [m].
        """
        p = params.landing
        return cls(
            models,
            solver,
            np.asarray(params.push_off.crouch),
            com_z_rest,
            p.kp_x,
            p.kd_x,
            p.kl_x,
            p.kp_z,
            p.kd_z,
            p.kp_posture,
            p.kd_posture,
            p.posture_weight,
        )

    def __call__(self, q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Return ``(q̈, τ)`` at the stance state."""
        if self._compiled:  # COM, its velocity and h_G from C++: no Python state update
            qp = cast(wbc.QPController, self.qp)  # _compiled: the QP is set
            com, vcom, momentum = qp.prepare(q, v)
            xdd = (
                -self.kp_x * (com[0] - self.models.toe_x)
                - self.kd_x * vcom[0]
                + self.kl_x * momentum[4] / (self.mass * com[2])
            )
            self.com_x.set_reference(xdd)
            res = qp.solve_prepared()
            return res.qdd, res.tau
        state = self.state.update(q, v)
        m = state.mass
        ang_y = state.centroidal_momentum[4]
        xdd = (
            -self.kp_x * (state.com[0] - self.models.toe_x)
            - self.kd_x * state.com_velocity[0]
            + self.kl_x * ang_y / (m * state.com[2])
        )
        self.com_x.set_reference(xdd)
        if self.qp is not None:
            res = self.qp.solve_state(state)
            return res.qdd, res.tau
        problem = wbc.build_qp(state, self.entries)
        n, k = problem.H.shape[0], problem.A.shape[0]
        kkt = np.zeros((n + k, n + k))
        kkt[:n, :n] = problem.H
        kkt[:n, n:] = problem.A.T
        kkt[n:, :n] = problem.A
        sol = np.linalg.solve(kkt, np.concatenate((-problem.g, problem.b)))
        qdd = sol[:n]
        return qdd, state.mass_matrix @ qdd + state.bias


def toe_jacobian_xz(models: JumperModels, data: pin.Data, q: np.ndarray) -> np.ndarray:
    """(2, 6) Jacobian of the toe point's world (x, z) velocity in the flight model."""
    model = models.flight
    fid = models.toe_frame_flight
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    return J[[0, 2], :].copy()
