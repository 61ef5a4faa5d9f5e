"""The highest squat jump within the body's limits: the push-off's OCP, solved by box-FDDP.

:func:`optimal_push_off` builds the push-off of :mod:`sim.optimal.model` over a fixed duration,
warm-starts it from the paper's com-zmp push-off rolled out with the OCP's own integrator (so
the first guess is dynamically feasible), and solves it with Crocoddyl's box-FDDP while the
constraints' penalty is raised tenfold from 10 to 1e6 (each solve warm-started by the last).
:meth:`OptimalPushOff.factory` replays the answer in the hybrid simulator (``sim.simulate``):
its torques with box-FDDP's own feedback gains about its trajectory, then the simulator's
take-off, flight and landing.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

import wbc
from wbc.checks import positive

from ..exceptions import InvalidParameter
from ..toe.controllers import CONTACTS, check_choice
from .track import DURATIONS, NODE_ROUNDING, paper_profile

PENALTIES = (1e1, 1e2, 1e3, 1e4, 1e5, 1e6)
"""The constraints' penalty weights, in turn (:class:`~sim.optimal.model.StancePushOff`), up
to the first whose converged answer meets every true bound to :data:`FEASIBLE`."""

FEASIBLE = 1e-4
"""The largest violation of a true bound (margins aside) an answer may keep: rad, rad/s, N,
m/s, kg m²/s or m, as each constraint's (:attr:`OptimalPushOff.violation`)."""

IDEAL_TOE = 1e4
"""The ideal contact's toe torque bound [N m]: a moment the ground gives whatever it is."""

CROUCH = (0.5, -2.0, 1.4)
"""The paper's crouch (ankle, knee, hip) [rad]."""

HUMAN_CROUCH = (-1.3, 1.7)
"""The human foot's flat crouch (knee, hip) [rad]: the human scenario's (``human_knee``,
``human_hip``); the ankle puts the COM above the middle of the foot."""

HEEL_OFF_SHARE = 0.6
"""The human foot's heel-off, as a share of the push-off's nodes: at 0.3 s and 10 ms nodes,
box-FDDP converges here with no bound violated (at 0.4 and 0.5 it stops short of them;
docs/optimal-jump.md)."""


@dataclass(frozen=True)
class OptimalPushOff:
    """The optimal push-off, node by node, and how it was found.

    Attributes:
        contact, effort_scale, mu, dt: the problem's (``dt``: the nodes' step [s]).
        t: node times [s] (N + 1); x: states ``(q, q̇)`` of the stance model (N + 1, 8).
        u: controls, torques over efforts (N, nu); tau: torques [N m] (N, 4), the toe's 0 in
            physical contact; gains: box-FDDP's feedback ``K`` (N, nu, 8).
        grf: the toe's ground force (x, z) [N] at each node (N, 2), from Pinocchio's ABA.
        apex: the COM's ballistic apex after the take-off at the last node [m].
        takeoff_com, takeoff_com_velocity: the COM and its velocity there (x, z) [m], [m/s].
        iterations: box-FDDP's iterations, all penalties; solve_time: [s]; converged: the last
            solve's own verdict.
        violation: constraint -> its largest violation of the true bound (margins aside; 0 is
            none): ranges [rad], velocity [rad/s], normal force [N], friction [N],
            countermovement [m/s]; at the take-off the angular momentum about the COM
            [kg m²/s], the COM's offset from the toe [m] and the normal force with no torque
            [N]; with the human foot, the normal force is each contact's, and "heel" how far
            the heel went below the ground after the heel-off [rad].
        foot: "toe" or "human"; heel_off: the human foot's first node on its toe (None for
            the toe's).
    """

    models: wbc.jumper.JumperModels
    contact: str
    effort_scale: float
    mu: float
    dt: float
    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    gains: np.ndarray
    grf: np.ndarray
    apex: float
    takeoff_com: tuple[float, float]
    takeoff_com_velocity: tuple[float, float]
    iterations: int
    solve_time: float
    converged: bool
    violation: dict
    foot: str = "toe"
    heel_off: int | None = None

    @property
    def duration(self) -> float:
        """The push-off's duration [s] (the take-off at the last node)."""
        return float(self.t[-1])

    def torque(self, q, v, t: float) -> np.ndarray:
        """The replayed torque [N m] at ``(q, v)``, time ``t``: box-FDDP's control law.

        ``u = u_k - K_k (x - x_k)`` at node ``k``'s state, clipped to the bounds, then
        ``τ = B u``; no torque after the horizon (the take-off). Stateless: a controller
        sampling at the nodes, as the OCP's controls are held over each (:meth:`controller`).
        """
        k = int(np.floor(t / self.dt + NODE_ROUNDING))
        if k >= len(self.u):
            return np.zeros(self.models.stance.nv)
        dx = np.concatenate((q, v)) - self.x[k]
        u = np.clip(self.u[k] - self.gains[k] @ dx, -1.0, 1.0)
        return self._B @ u

    def controller(self):
        """A torque law ``(q, v, t) -> τ`` that samples :meth:`torque` once a node.

        The state read at the first call inside node ``k`` sets its torques, held until node
        ``k + 1``: the zero-order hold the OCP's dynamics assume (Crocoddyl's RK4 over the
        node), so the simulator's RK4 at 1 ms reproduces the optimum's states (to 4e-7 m of
        COM along the push-off, measured at 4 ms nodes).
        """
        held: dict[int, np.ndarray] = {}

        def law(q, v, t: float) -> np.ndarray:
            k = int(np.floor(t / self.dt + NODE_ROUNDING))
            if k not in held:  # (an event's bisection inside a node reads the held torques)
                held[k] = self.torque(q, v, t)
            return held[k]

        return law

    @property
    def _B(self) -> np.ndarray:
        return _actuation(self.models.stance, self.contact, self.effort_scale)

    def simulate(self):
        """The push-off tracked in the hybrid simulator, then its flight and landing.

        The whole-body controller's contact QP tracks this control law with the limits as
        hard rows (:func:`sim.optimal.track.tracking_factory`).
        """
        from ..simulator import simulate
        from .track import tracking_factory, tracking_params

        params = tracking_params(self.duration, self.effort_scale)
        return simulate(tracking_factory(self), contact=self.contact, params=params)


def _actuation(model, contact: str, effort_scale: float) -> np.ndarray:
    effort = np.asarray(model.effortLimit, dtype=float).copy() * effort_scale
    effort[0] = IDEAL_TOE if contact == "ideal" else 0.0
    act = np.flatnonzero(effort > 0.0)
    B = np.zeros((model.nv, len(act)))
    B[act, np.arange(len(act))] = effort[act]
    return B


def _node(model, effort, mu, dt: float):
    """One running node of the OCP: the push-off's model integrated by Crocoddyl's RK4."""
    import crocoddyl

    from .model import StancePushOff

    node = StancePushOff(model, effort, mu)
    return crocoddyl.IntegratedActionModelRK(node, crocoddyl.RKType.four, dt)


def _warm_start(models, q0, nodes, B: np.ndarray):
    """The paper's com-zmp push-off rolled out through the OCP's nodes: a feasible guess.

    Eq. 17 with PD on the COM, the torques clipped to the bounds and held over each node, the
    next state the node's own (no gap between the nodes).
    """
    from .model import roll_out

    model = models.stance
    dt = nodes[0].dt
    state, data = wbc.RobotState(model), model.createData()
    pin.centerOfMass(model, data, q0)
    profile = paper_profile(len(nodes) * dt, float(data.com[0][2]))
    pinv = np.linalg.pinv(B)

    def com_zmp(k, q, v):
        state.update(q, v)
        t = k * dt
        az = (
            profile.acceleration(t)
            + 100.0 * (profile.position(t) - state.com[2])
            + 20.0 * (profile.velocity(t) - state.com_velocity[2])
        )
        ax = -100.0 * (state.com[0] - models.toe_x) - 20.0 * state.com_velocity[0]
        qdd = wbc.paper.com_zmp_control(state, -1.2, ax, az, models.toe_x).qdd
        return np.clip(pinv @ pin.rnea(model, data, q, v, qdd), -1.0, 1.0)

    return roll_out(model, q0, nodes, com_zmp)


def optimal_push_off(
    effort_scale: float = 1.0,
    contact: str = "physical",
    duration: float = 0.3,
    dt: float = 0.004,
    mu: float = 0.8,
    crouch=None,
    models: wbc.jumper.JumperModels | None = None,
    max_iterations: int = 200,
    foot: str = "toe",
    heel_off: float | None = None,
) -> OptimalPushOff:
    """The push-off from the crouch at rest that gives the highest apex, within the limits.

    Args:
        effort_scale: a factor > 0 on the URDF's efforts.
        contact: "physical" (the toe's torque withheld) or "ideal" (any toe moment).
        duration: the push-off's duration [s], in [0.1, 0.6]; the take-off at its end.
        dt: the nodes' step [s], in [1e-3, 1e-2].
        mu: friction coefficient at the toe, > 0.
        crouch: the start's (ankle, knee, hip) [rad], at rest with the COM above the toe
            (default :data:`CROUCH`); with the human foot, flat with the COM above the middle
            of the foot, its ankle solved and its knee and hip used (default
            :data:`HUMAN_CROUCH`).
        models: the jumper's (``wbc.jumper.load_models()`` by default).
        max_iterations: box-FDDP's iterations per penalty weight.
        foot: "toe" (the paper's) or "human": a flat-footed start (:mod:`sim.optimal.flat`),
            the heel off at ``heel_off`` of the push-off, then the paper's passive toe
            (physical contact only).
        heel_off: the heel-off's share of the push-off's nodes, in (0, 1), with the human foot
            only (default :data:`HEEL_OFF_SHARE`).

    Raises:
        InvalidParameter: a bad argument, named.
    """
    import crocoddyl

    from ..simulator import initial_crouch
    from .flat import hold_warm_start, human_nodes
    from .model import StancePushOff

    def number(name, value, lo, hi, expected):
        try:
            value = positive(name, value, expected)
        except wbc.InvalidInput:
            raise InvalidParameter(name, value, expected) from None
        if not lo <= value <= hi:
            raise InvalidParameter(name, value, expected)
        return value

    effort_scale = number("effort_scale", effort_scale, 0.0, 10.0, "a factor in (0, 10]")
    check_choice("contact", contact, CONTACTS)
    duration = number("duration", duration, *DURATIONS, "a duration in [0.1, 0.6] s")
    dt = number("dt", dt, 1e-3, 1e-2, "a step in [1e-3, 1e-2] s")
    mu = number("mu", mu, 0.0, 5.0, "a friction coefficient in (0, 5]")
    check_choice("foot", foot, ("toe", "human"))
    if foot == "human" and contact != "physical":
        raise InvalidParameter("contact", contact, "'physical' with foot 'human' (its toe)")
    if heel_off is not None and foot != "human":  # it would be ignored
        raise InvalidParameter("heel_off", heel_off, "None with foot 'toe' (no heel)")
    heel_off = HEEL_OFF_SHARE if heel_off is None else heel_off
    if not (isinstance(heel_off, float | int) and 0.0 < heel_off < 1.0):
        raise InvalidParameter("heel_off", heel_off, "a share of the push-off in (0, 1)")
    if models is None:
        models = wbc.jumper.load_models()
    model = models.stance
    n = max(int(round(duration / dt)), 2)
    B = _actuation(model, contact, effort_scale)
    effort = B.sum(axis=1)
    if foot == "human":
        from ..human import flat_crouch, heel_distance

        knee, hip = HUMAN_CROUCH if crouch is None else tuple(crouch)[1:]
        q0 = flat_crouch(models, knee, hip)
        k_off = min(max(int(round(heel_off * n)), 1), n - 1)
        running = human_nodes(model, effort, mu, heel_distance(models), n, k_off)
        nodes = [crocoddyl.IntegratedActionModelRK(m, crocoddyl.RKType.four, dt) for m in running]
        xs, us = hold_warm_start(model, q0, nodes, effort)
    else:
        q0 = initial_crouch(models, CROUCH if crouch is None else crouch)
        nodes = [_node(model, effort, mu, dt) for _ in range(n)]
        running = [node.differential for node in nodes]
        xs, us = _warm_start(models, q0, nodes, B)
    terminal = StancePushOff(model, effort, mu, terminal=True, toe_x=models.toe_x)
    problem = crocoddyl.ShootingProblem(
        np.concatenate((q0, np.zeros(model.nv))),
        nodes,
        crocoddyl.IntegratedActionModelEuler(terminal, 0.0),
    )
    solver = crocoddyl.SolverBoxFDDP(problem)
    solver.th_stop = 1e-5  # (1e-6: the same answer to 5e-4 m in 23 % more iterations; at 1e-9
    # every penalty ran its 200)
    start, iterations, converged = time.perf_counter(), 0, False
    for weight in PENALTIES:
        for m in (*running, terminal):
            m.penalty = weight
        with np.errstate(over="ignore", invalid="ignore"):  # a line search's diverging trial
            converged = solver.solve(xs, us, max_iterations, True)
        iterations += solver.iter
        xs, us = list(solver.xs), list(solver.us)
        violation, _, _ = _violations(models, mu, np.array(xs), list(us), running, terminal)
        if converged and max(violation.values()) <= FEASIBLE:
            break  # every true bound holds: a higher weight only pushes further inside
    solve_time = time.perf_counter() - start
    x, u = np.array(xs), np.array(us)
    heel = k_off if foot == "human" else None
    return _result(models, contact, effort_scale, mu, dt, x, u, solver, running, terminal,
                   iterations, solve_time, converged, foot, heel)  # fmt: skip


def _violations(models, mu: float, x, u, running, terminal) -> tuple[dict, np.ndarray, np.ndarray]:
    """Each constraint's largest violation of its true bound, the ground force, the torques.

    The violations are measured from the true bounds (margins aside); the force is (x, z) at
    each node [N] and the torques ``τ`` [N m] each node's (a flat node's toe torque is the
    ground's moment).
    """
    from .flat import FlatPushOff
    from .model import TAKEOFF_MOMENTUM, TAKEOFF_OFFSET

    model = models.stance
    nv, mass = model.nv, pin.computeTotalMass(model)
    forces, normal, vz, taus, heel = [], [], [], [], [0.0]
    for k, node in enumerate(running):
        data = node.createData()
        fx, fz, tau = node.ground(data, x[k], u[k])
        forces.append((fx, fz))
        taus.append(tau)
        vz.append(data.pin.hg.linear[2] / mass)
        if isinstance(node, FlatPushOff):  # the toe's and the heel's, each >= 0
            normal.append(min(fz - tau[0] / node.length, tau[0] / node.length))
        else:
            normal.append(fz)
            if node.heel is not None:  # the heel above the ground
                heel.append(max(-float(x[k][0]), 0.0))
    grf = np.array(forces)
    lo = np.concatenate((model.lowerPositionLimit, -model.velocityLimit))
    hi = np.concatenate((model.upperPositionLimit, model.velocityLimit))
    over = np.maximum(lo - x, 0.0) + np.maximum(x - hi, 0.0)
    over[:, 0] = over[:, nv] = 0.0  # the toe hinge: no range, no motor
    pdata = terminal.createData()
    terminal.calc(pdata, x[-1])
    momentum, offset, pull = np.asarray(pdata.g)[2 * nv :]
    violation = {
        "range": float(over[:, 1:nv].max(initial=0.0)),
        "velocity": float(over[:, nv + 1 :].max(initial=0.0)),
        "normal_force": float(np.maximum(-np.array(normal), 0.0).max(initial=0.0)),
        "friction": float(np.maximum(np.abs(grf[:, 0]) - mu * grf[:, 1], 0.0).max(initial=0.0)),
        "countermovement": float(np.maximum(-np.array(vz), 0.0).max(initial=0.0)),
        "heel": max(heel),
        "takeoff_momentum": max(abs(float(momentum)) - TAKEOFF_MOMENTUM, 0.0),
        "takeoff_offset": max(abs(float(offset)) - 1.0, 0.0) * TAKEOFF_OFFSET,
        "takeoff_force": max(float(pull) * mass * terminal.gravity, 0.0),
    }
    return violation, grf, np.array(taus)


def _result(models, contact, effort_scale, mu, dt, x, u, solver, running, terminal, iterations,
            solve_time, converged, foot, heel_off) -> OptimalPushOff:  # fmt: skip
    violation, grf, tau = _violations(models, mu, x, list(u), running, terminal)
    pdata = terminal.createData()
    apex = terminal.apex(pdata, x[-1])
    com, vcom = pdata.pin.com[0], pdata.pin.vcom[0]
    gains = np.array([np.asarray(K) for K in solver.K])
    return OptimalPushOff(
        models=models,
        contact=contact,
        effort_scale=effort_scale,
        mu=mu,
        dt=dt,
        t=np.arange(len(x)) * dt,
        x=x,
        u=u,
        tau=tau,
        gains=gains,
        grf=grf,
        apex=float(apex),
        takeoff_com=(float(com[0]), float(com[2])),
        takeoff_com_velocity=(float(vcom[0]), float(vcom[2])),
        iterations=int(iterations),
        solve_time=float(solve_time),
        converged=bool(converged),
        violation=violation,
        foot=foot,
        heel_off=heel_off,
    )
