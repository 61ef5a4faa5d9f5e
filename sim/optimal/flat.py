"""The human foot's flat phase as a node of the push-off's OCP (``jumper optimize --foot human``).

Both contacts closed, the foot flat: the stance model's toe hinge α held at 0 (α̇ = α̈ = 0), the
joints' dynamics the reduced model's (Pinocchio's ``buildReducedModel`` with the foot welded to
the ground, as :class:`sim.human.stance.FlatStance` integrates them). The ground's wrench follows
from the stance model's RNEA at ``(q, q̇, (0, q̈))``: the force ``(f_x, f_z)`` (its centroidal
form, ``ṗ - m g``) and the moment ``τ_α`` about +y at the toe, which two vertical point forces
carry: the heel's ``τ_α / L`` and the toe's ``f_z - τ_α / L`` (L the heel's distance behind the
toe, :func:`sim.human.heel_distance`). The rows, as :class:`~sim.optimal.model.StancePushOff`'s
and penalized as they are: the state's ranges, the toe's and the heel's normal forces >= 0 (the
CoP inside the sole), friction on the total, no countermovement; on the last flat node the
heel's force at most :data:`HEEL_OFF` body weights: the heel leaves the ground there, unloaded.
"""

from __future__ import annotations

import crocoddyl
import numpy as np
import pinocchio as pin

from .model import (
    FORCE_MARGIN,
    HEEL_MARGIN,
    RISE_MARGIN,
    StancePushOff,
    _Data,
    roll_out,
    state_bounds,
)

HUMAN_DT = 0.01
"""``jumper optimize --foot human``'s node step [s]: its flat nodes cost about three times the
toe's, and 10 ms solves in about a minute here."""

HEEL_OFF = 0.02
"""The last flat node's heel force at most [body weights]: the heel-off, where it is unloaded."""


class FlatPushOff(StancePushOff):
    """One flat-footed node of the push-off (the human foot's, before heel-off).

    Args:
        model: the stance model (``wbc.jumper.load_models().stance``).
        effort: torque bound per coordinate [N m] (the toe's is the ground's: 0 here).
        mu: friction coefficient at the foot.
        length: the heel's distance behind the toe [m].
        last: the last flat node (its heel force at the heel-off's).
        w_u: weight of ``½ |u|²``.
    """

    def __init__(self, model, effort, mu, length, last=False, w_u=1e-4):
        self.model, self.terminal, self.w_u, self.toe_x = model, False, w_u, 0.0
        nv = model.nv
        self.act = np.flatnonzero(np.asarray(effort, dtype=float)[1:] > 0.0) + 1  # no toe motor
        nu = len(self.act)
        self.B = np.zeros((nv, nu))
        self.B[self.act, np.arange(nu)] = np.asarray(effort, dtype=float)[self.act]
        # rows: x (ranges, velocities); the toe's and the heel's normal forces, two friction
        # facets (in body weights); the COM's vertical velocity
        crocoddyl.DifferentialActionModelAbstract.__init__(
            self, crocoddyl.StateVector(2 * nv), nu, 1, 2 * nv + 5, 0
        )
        self.u_lb, self.u_ub = -np.ones(nu), np.ones(nu)
        self._luu = w_u * np.eye(nu)
        self._upper = np.triu_indices(nv - 1, 1)  # the reduced ABA's M⁻¹: its upper triangle
        self.penalty = 0.0
        self.mass = pin.computeTotalMass(model)
        self.gravity = float(np.linalg.norm(model.gravity.linear))
        self._weight_vector = self.mass * np.asarray(model.gravity.linear)
        self.length = float(length)
        self.reduced = pin.buildReducedModel(model, [1], np.zeros(model.nq))
        mu_in = mu * (1.0 - FORCE_MARGIN)
        # (toe, heel, friction -, friction +) from (f_x, f_z, τ_α), in body weights
        self.W = np.array(
            [
                [0.0, 1.0, -1.0 / self.length],
                [0.0, 0.0, 1.0 / self.length],
                [-1.0, mu_in, 0.0],
                [1.0, mu_in, 0.0],
            ]
        ) / (self.mass * self.gravity)
        lo, hi = state_bounds(model)
        lo[0], hi[0] = -np.inf, np.inf  # α: held at 0 by the dynamics
        heel_top = HEEL_OFF if last else np.inf
        margin = FORCE_MARGIN / 2.0  # each contact's share of the stance's least normal force
        self.lower = np.r_[lo, margin, 0.0, 0.0, 0.0, RISE_MARGIN]
        self.upper = np.r_[hi, np.inf, heel_top, np.inf, np.inf, np.inf]

    def createData(self):  # noqa: D102 (Crocoddyl's)
        return _FlatData(self)

    def wrench(self, data, x, u):
        """``(q, q̇, q̈, (f_x, f_z, τ_α))`` of the stance at a flat node (α = α̇ = 0)."""
        nv = self.model.nv
        q, v, a = x[:nv].copy(), x[nv:].copy(), np.empty(nv)  # (np.r_: a third of the solve)
        q[0] = v[0] = a[0] = 0.0
        tau = (self.B @ u)[1:]
        a[1:] = pin.aba(self.reduced, data.reduced, q[1:], v[1:], tau)
        m, d = self.model, data.pin
        pin.computeCentroidalMomentumTimeVariation(m, d, q, v, a)
        force = d.dhg.linear - self._weight_vector
        moment = pin.rnea(m, d, q, v, a)[0]
        return q, v, a, np.array([force[0], force[2], moment])

    def ground(self, data, x, u) -> tuple[float, float, np.ndarray]:
        """The ground force ``(f_x, f_z)`` [N] at a flat node and the torques ``τ`` [N m].

        The toe's is the ground's moment, as the simulator's flat stance records it.
        """
        _, _, _, (fx, fz, moment) = self.wrench(data, x, u)
        tau = self.B @ u
        tau[0] = moment
        return float(fx), float(fz), tau

    def calc(self, data, x, u=None):  # noqa: D102 (Crocoddyl's)
        nv = self.model.nv
        if u is None:
            u = np.zeros(self.nu)
        q, v, a, wrench = self.wrench(data, x, u)
        data.xout_view[:] = a
        g = data.g_view
        g[: 2 * nv] = x
        g[2 * nv : 2 * nv + 4] = self.W @ wrench
        g[-1] = data.pin.hg.linear[2] / self.mass  # ż_c [m/s]
        data.cost = 0.5 * self.w_u * float(u @ u) + self._penalty(data)

    def calcDiff(self, data, x, u=None):  # noqa: D102 (Crocoddyl's)
        nv = self.model.nv
        if u is None:
            u = np.zeros(self.nu)
        q, v, a, _ = self.wrench(data, x, u)
        r, rd = self.reduced, data.reduced
        pin.computeABADerivatives(r, rd, q[1:], v[1:], (self.B @ u)[1:])
        minv = np.array(rd.Minv)
        upper = self._upper
        minv[upper[::-1]] = minv[upper]
        # q̈ = (0, q̈_j): its derivatives in x = (α, q_j, α̇, v_j) and u
        da_dx = np.zeros((nv, 2 * nv))
        da_dx[1:, 1:nv], da_dx[1:, nv + 1 :] = rd.ddq_dq, rd.ddq_dv
        da_du = np.zeros((nv, self.nu))
        da_du[1:] = minv @ self.B[1:]
        data.Fx_view[:, :] = da_dx
        data.Fu_view[:, :] = da_du
        m, d = self.model, data.pin
        # the moment: the RNEA's first row, its q̈ through the dynamics
        dtau_dq, dtau_dv, dtau_da = pin.computeRNEADerivatives(m, d, q, v, a)
        m_row = dtau_da[0] + 0.0  # M's first row, in its upper triangle (the RNEA's)
        dm = np.zeros(2 * nv)
        dm[1:nv], dm[nv + 1 :] = dtau_dq[0, 1:], dtau_dv[0, 1:]
        dm += m_row @ da_dx
        dm_du = m_row @ da_du
        # the force: the centroidal dynamics', its q̈ through the dynamics
        dh_dq, dhd_dq, dhd_dv, dhd_da = pin.computeCentroidalDynamicsDerivatives(m, d, q, v, a)
        df = np.zeros((2, 2 * nv))
        df[:, 1:nv], df[:, nv + 1 :] = dhd_dq[[0, 2], 1:], dhd_dv[[0, 2], 1:]
        df += dhd_da[[0, 2]] @ da_dx
        df_du = dhd_da[[0, 2]] @ da_du
        dw, dw_du = np.vstack((df, dm)), np.vstack((df_du, dm_du))
        rows = slice(2 * nv, 2 * nv + 4)
        data.Gx_view[rows, :] = self.W @ dw
        data.Gu_view[rows, :] = self.W @ dw_du
        data.Gx_view[-1, :] = 0.0
        data.Gx_view[-1, 1:nv] = dh_dq[2, 1:] / self.mass
        data.Gx_view[-1, nv + 1 :] = dhd_da[2, 1:] / self.mass  # h = A_G q̇
        data.Gu_view[-1, :] = 0.0
        self._cost_diff(data, u)


class _FlatData(_Data):
    def __init__(self, model: FlatPushOff):
        super().__init__(model)
        self.reduced = model.reduced.createData()


def human_nodes(model, effort, mu: float, length: float, n: int, heel_off: int) -> list:
    """The human foot's running nodes: ``heel_off`` flat ones, then the toe's, heel up."""
    flat = [FlatPushOff(model, effort, mu, length, last=k == heel_off - 1) for k in range(heel_off)]
    toe = [
        StancePushOff(model, effort, mu, heel=HEEL_MARGIN if k else 0.0)
        for k in range(n - heel_off)
    ]
    return flat + toe


def hold_warm_start(model, q0, nodes, effort) -> tuple[list, list]:
    """The crouch held, rolled out through the OCP's nodes: the human foot's first guess.

    Gravity's torques at each node's state, clipped to the efforts: no gap between the nodes.
    """
    data, zero = model.createData(), np.zeros(model.nv)

    def hold(k, q, v):
        return np.clip(pin.rnea(model, data, q, v, zero)[1:] / effort[1:], -1.0, 1.0)

    return roll_out(model, q0, nodes, hold)
