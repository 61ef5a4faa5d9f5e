"""The stance push-off as a Crocoddyl action model whose dynamics are this process's Pinocchio.

Crocoddyl 3.2.1 from PyPI beside pin 4.1 reads a ``pin.Model`` with another layout: its
``DifferentialActionModelFreeFwdDynamics`` on the jumper's stance model (and on Pinocchio's own
sample manipulator) sees no gravity (``q̈ = M⁻¹ τ``, where ``pin.aba`` gives
``M⁻¹ (τ - g)``). So Crocoddyl is used here as the solver only (box-FDDP, on
``crocoddyl.StateVector``), and every term is computed by :mod:`pinocchio` in Python: ABA and
its analytical derivatives, the centroidal dynamics and their derivatives, the COM.

The model, with ``x = (q, q̇)`` of the stance model (toe hinge α, ankle β, knee γ, hip δ) and
the controls ``u`` the actuated joints' torques over their efforts (``τ = B u``, ``|u| <= 1``:
box-FDDP's bounds; the toe's torque is withheld in physical contact, free in ideal contact):

- dynamics ``q̈ = ABA(q, q̇, B u)``, integrated by Crocoddyl's RK4 (the simulator's integrator:
  the optimum's torques, held over each node, reproduce its states in the simulator);
- constraints, as a quadratic penalty of weight :attr:`StancePushOff.penalty` raised over the
  solve (:func:`sim.optimal.solve.optimal_push_off`), each with a margin inside the true
  bound: the joint ranges and velocity limits; the ground force at the toe (``f = ṗ - m g``,
  from the centroidal dynamics) unilateral, ``f_z >= 0``, and inside the friction cone,
  ``|f_x| <= μ f_z``; no countermovement, ``ż_c >= 0`` (a squat jump); each measured at the
  four stages of the node's RK4 (its penalty the node's integral); at the take-off (the last
  state) the angular momentum about the COM within :data:`TAKEOFF_MOMENTUM`, the COM within
  :data:`TAKEOFF_OFFSET` of the toe (a body that leaves spinning, or leaning, does not land on
  its toe), and the normal force with no torque at most zero: the toe leaves as the push
  stops;
- cost: ``½ w_u |u|²`` per node (small), and at the end ``½ (apex - target)²`` with
  ``apex = z_c + max(ż_c, 0)² / 2 g``, the ballistic apex of the COM after take-off, and a
  target above any reachable apex: the same minimizer as the highest apex.
"""

from __future__ import annotations

import crocoddyl
import numpy as np
import pinocchio as pin

RANGE_MARGIN = 5e-3
"""Inside each joint's range [rad] and velocity limit [rad/s] the penalty is measured from. At
1e-3, at 0.7 of the efforts, the optimum's ankle ended 7.6e-4 rad past its range: the running
penalty is the node's integral (its weight times dt)."""

FORCE_MARGIN = 0.05
"""The normal force the penalty asks at least [body weights], and friction at ``μ (1 - margin)``:
5 % inside the cone, so that the optimum stays trackable where the simulator's steps differ
from the nodes (docs/tolerances.md)."""

HEEL_MARGIN = 1e-3
"""The human foot's heel angle above the ground the penalty asks after heel-off [rad], from the
second toe node on (the first leaves from 0: a margin there is a violation it cannot help). At
0 the heel ended 1.2e-3 rad below the ground."""

RISE_MARGIN = 1e-3
"""The COM's vertical velocity the penalty asks at least [m/s] (its bound: 0, no
countermovement): the optimum waits at the crouch on this boundary, and measured from 0 its
violations of 1e-5 m/s kept box-FDDP from converging at the highest penalties."""

TAKEOFF_MOMENTUM = 0.05
"""The take-off's bound on the angular momentum about the COM [kg m²/s]. Unbounded, the optimum
leaves with -21.5 kg m²/s (-1.6 rad/s over a flight of a second) and lands on its heel; at
0.5 its toe came down 9 cm ahead of the COM and slipped."""

TAKEOFF_OFFSET = 0.005
"""The take-off's bound on the COM's horizontal distance from the toe [m]: with no spin, the
body lands as it left, and the landing on the toe needs the COM above it."""

TAKEOFF_INSET = 0.2
"""The penalty's take-off momentum and offset are measured this fraction inside their bounds."""

TAKEOFF_PULL = 0.01
"""The take-off's normal force with no torque, at most, as the penalty measures it [body
weights] (its bound is 0: the toe leaves as the push stops)."""

APEX_TARGET = 4.0
"""The apex the terminal cost pulls towards [m]: above any the jumper reaches (2.5 m)."""


def roll_out(model, q0, nodes, law) -> tuple[list, list]:
    """States and controls from rest at ``q0`` through the OCP's ``nodes``.

    The controls ``law(k, q, v)`` held over node ``k``: a first guess without gaps.
    """
    x = np.concatenate((q0, np.zeros(model.nv)))
    xs, us = [x.copy()], []
    for k, node in enumerate(nodes):
        u = law(k, x[: model.nq], x[model.nq :])
        step = node.createData()
        node.calc(step, x, u)
        x = np.array(step.xnext)
        xs.append(x.copy())
        us.append(u)
    return xs, us


def state_bounds(model) -> tuple[np.ndarray, np.ndarray]:
    """The state's bounds the penalty measures from.

    The ranges and velocity limits, each :data:`RANGE_MARGIN` inside; none on the toe hinge's
    rate (no motor) or on a joint without them.
    """
    lo = np.r_[model.lowerPositionLimit, -model.velocityLimit]
    hi = np.r_[model.upperPositionLimit, model.velocityLimit]
    free = ~np.isfinite(lo) | (np.abs(lo) > 1e10)
    lo[free], hi[free] = -np.inf, np.inf
    lo, hi = lo + RANGE_MARGIN, hi - RANGE_MARGIN
    lo[model.nv], hi[model.nv] = -np.inf, np.inf
    return lo, hi


class StancePushOff(crocoddyl.DifferentialActionModelAbstract):
    """One node of the push-off (or, with ``terminal``, the take-off's apex cost).

    Args:
        model: the stance model (``wbc.jumper.load_models().stance``).
        effort: torque bound per coordinate [N m] (0: withheld, the physical toe).
        mu: friction coefficient at the toe.
        terminal: the take-off node (no control; the apex cost).
        w_u: weight of ``½ |u|²``.
        toe_x: the toe's x in the stance model [m] (the take-off's COM offset is from it).
        heel: a foot with a heel (the human foot's, after heel-off): the least α [rad] the
            penalty asks (the heel above the ground, α >= 0); None: no bound (the toe's).
    """

    def __init__(self, model, effort, mu, terminal=False, w_u=1e-4, toe_x=0.0, heel=None):
        self.model, self.terminal, self.w_u, self.toe_x = model, terminal, w_u, float(toe_x)
        self.heel = heel
        nv = model.nv
        self.act = np.flatnonzero(np.asarray(effort) > 0.0)
        nu = len(self.act)
        self.B = np.zeros((nv, nu))
        self.B[self.act, np.arange(nu)] = np.asarray(effort)[self.act]
        # rows: x (ranges, velocities); in a running node the ground force (f_z, two friction
        # facets, in body weights) and the COM's vertical velocity (no countermovement); at the
        # take-off the angular momentum about the COM, the COM's offset from the toe and the
        # normal force with no torque (in body weights: the toe leaves as the push stops)
        ng = 2 * nv + (3 if terminal else 4)
        crocoddyl.DifferentialActionModelAbstract.__init__(
            self, crocoddyl.StateVector(2 * nv), nu, 1, ng, 0
        )
        self.mass = pin.computeTotalMass(model)
        self.gravity = float(np.linalg.norm(model.gravity.linear))
        weight = self.mass * self.gravity
        mu_in = mu * (1.0 - FORCE_MARGIN)
        self.S = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, mu_in], [1.0, 0.0, mu_in]]) / weight
        lo, hi = state_bounds(model)
        if heel is not None:  # the heel above the ground: α >= 0
            lo[0] = heel
        if terminal:
            # the offset in fractions of its bound (a millimetre weighs as a fifth of it, not as
            # 1e-3 of a unit)
            inside = 1.0 - TAKEOFF_INSET
            momentum = TAKEOFF_MOMENTUM * inside
            self.lower = np.r_[lo, -momentum, -inside, -np.inf]
            self.upper = np.r_[hi, momentum, inside, -TAKEOFF_PULL]
        else:
            self.lower = np.r_[lo, FORCE_MARGIN, 0.0, 0.0, RISE_MARGIN]
            self.upper = np.r_[hi, np.inf, np.inf, np.inf, np.inf]
        self.u_lb, self.u_ub = -np.ones(nu), np.ones(nu)
        self.penalty = 0.0
        self._weight_vector = self.mass * np.asarray(model.gravity.linear)  # m g, as a vector
        self._upper = np.triu_indices(nv, 1)  # ABA's M⁻¹: its upper triangle only
        self._luu = self.w_u * np.eye(nu)  # the effort's Hessian: constant

    def createData(self):  # noqa: D102 (Crocoddyl's)
        return _Data(self)

    def apex(self, data, x) -> float:
        """The COM's ballistic apex after a take-off at ``x`` [m] (and the COM in ``data``)."""
        nv = self.model.nv
        pin.centerOfMass(self.model, data.pin, x[:nv], x[nv:])
        vz = float(data.pin.vcom[0][2])
        return float(data.pin.com[0][2]) + max(vz, 0.0) ** 2 / (2.0 * self.gravity)

    def ground(self, data, x, u) -> tuple[float, float, np.ndarray]:
        """The toe's ground force ``(f_x, f_z)`` [N] at a node and its torques ``τ`` [N m]."""
        m, d, nv = self.model, data.pin, self.model.nv
        q, v, tau = x[:nv], x[nv:], self.B @ u
        a = pin.aba(m, d, q, v, tau)
        pin.computeCentroidalMomentumTimeVariation(m, d, q, v, a)
        force = d.dhg.linear - self._weight_vector
        return float(force[0]), float(force[2]), tau

    def calc(self, data, x, u=None):  # noqa: D102 (Crocoddyl's)
        m, d, nv = self.model, data.pin, self.model.nv
        q, v = x[:nv], x[nv:]
        data.g_view[: 2 * nv] = x
        if self.terminal or u is None:
            data.xout[:] = 0.0
            data.r[0] = self.apex(data, x) - APEX_TARGET
            a = pin.aba(m, d, q, v, np.zeros(nv))
            pin.computeCentroidalMomentumTimeVariation(m, d, q, v, a)
            force = d.dhg.linear - self.mass * m.gravity.linear
            data.g[2 * nv :] = (
                d.hg.angular[1],
                (d.com[0][0] - self.toe_x) / TAKEOFF_OFFSET,
                self.S[0] @ force,
            )
            data.cost = 0.5 * float(data.r[0]) ** 2 + self._penalty(data)
            return
        a = pin.aba(m, d, q, v, self.B @ u)
        data.xout_view[:] = a
        pin.computeCentroidalMomentumTimeVariation(m, d, q, v, a)
        g = data.g_view
        g[2 * nv : 2 * nv + 3] = self.S @ (d.dhg.linear - self._weight_vector)
        g[-1] = d.hg.linear[2] / self.mass  # ż_c [m/s]
        data.cost = 0.5 * self.w_u * float(u @ u) + self._penalty(data)

    def calcDiff(self, data, x, u=None):  # noqa: D102 (Crocoddyl's)
        m, d, nv = self.model, data.pin, self.model.nv
        q, v = x[:nv], x[nv:]
        if self.terminal or u is None:
            pin.computeABADerivatives(m, d, q, v, np.zeros(nv))
            dh_dq, dhd_dq, dhd_dv, dhd_da = pin.computeCentroidalDynamicsDerivatives(
                m, d, q, v, d.ddq.copy()
            )  # h = A_G q̇: dh/dq̇ = dḣ/dq̈ = A_G
            data.Gx[2 * nv, :nv], data.Gx[2 * nv, nv:] = dh_dq[4], dhd_da[4]
            data.Gx[2 * nv + 1, :nv] = pin.jacobianCenterOfMass(m, d, q)[0] / TAKEOFF_OFFSET
            data.Gx[2 * nv + 1, nv:] = 0.0
            data.Gx[2 * nv + 2, :nv] = self.S[0] @ (dhd_dq[:3] + dhd_da[:3] @ d.ddq_dq)
            data.Gx[2 * nv + 2, nv:] = self.S[0] @ (dhd_dv[:3] + dhd_da[:3] @ d.ddq_dv)
            pin.computeForwardKinematicsDerivatives(m, d, q, v, np.zeros(nv))
            pin.centerOfMass(m, d, q, v)
            dvcom_dq = pin.getCenterOfMassVelocityDerivatives(m, d)
            jz = pin.jacobianCenterOfMass(m, d, q)[2]
            vz = max(float(d.vcom[0][2]), 0.0)
            row = np.r_[jz + vz / self.gravity * dvcom_dq[2], vz / self.gravity * jz]
            r = self.apex(data, x) - APEX_TARGET
            data.Lx[:] = r * row
            data.Lxx[:, :] = np.outer(row, row)  # Gauss-Newton
            self._penalty_diff(data)
            return
        pin.computeABADerivatives(m, d, q, v, self.B @ u)
        minv, ddq_dq, ddq_dv = data.minv, data.ddq_dq, data.ddq_dv
        minv[:, :] = data.Minv_view
        minv[self._upper[::-1]] = minv[self._upper]
        fx, fu, gx, gu = data.Fx_view, data.Fu_view, data.Gx_view, data.Gu_view
        fx[:, :nv] = ddq_dq
        fx[:, nv:] = ddq_dv
        fu[:, :] = minv @ self.B
        dh_dq, dhd_dq, dhd_dv, dhd_da = pin.computeCentroidalDynamicsDerivatives(
            m, d, q, v, data.ddq.copy()
        )
        rows = slice(2 * nv, 2 * nv + 3)
        gx[rows, :nv] = self.S @ (dhd_dq[:3] + dhd_da[:3] @ ddq_dq)
        gx[rows, nv:] = self.S @ (dhd_dv[:3] + dhd_da[:3] @ ddq_dv)
        gu[rows, :] = self.S @ (dhd_da[:3] @ fu)
        gx[-1, :nv] = dh_dq[2] / self.mass
        gx[-1, nv:] = dhd_da[2] / self.mass  # h = A_G q̇: dh/dq̇ = dḣ/dq̈ = A_G
        self._cost_diff(data, u)

    def _penalty(self, data) -> float:
        g, over = data.g_view, data.violation
        np.maximum(g, self.lower, out=over)
        np.minimum(over, self.upper, out=over)
        np.subtract(g, over, out=over)  # g minus its nearest point in [lower, upper]
        return 0.5 * self.penalty * float(over @ over)

    def _cost_diff(self, data, u) -> None:
        """The cost's derivatives: the effort's ``w_u |u|^2 / 2``, then the penalty's."""
        data.Lx_view[:] = 0.0
        data.Lxx_view[:, :] = 0.0
        data.Lxu_view[:, :] = 0.0
        data.Lu_view[:] = self.w_u * u
        data.Luu_view[:, :] = self._luu
        self._penalty_diff(data)

    def _penalty_diff(self, data) -> None:
        """The penalty's gradient and Gauss-Newton Hessian, added to the cost's.

        The state's own rows (ranges, velocities) are unit rows of ``G_x``: their terms are
        diagonal; only the other rows are multiplied out.
        """
        weight, r, n = self.penalty, data.violation, 2 * self.model.nv
        if not weight:
            return
        lx, lxx = data.Lx_view, data.Lxx_view
        box = np.nonzero(r[:n])[0]
        if box.size:
            lx[box] += weight * r[box]
            lxx[box, box] += weight
        rows = n + np.nonzero(r[n:])[0]
        if not rows.size:
            return
        gx, wr = data.Gx_view[rows], weight * r[rows]
        lx += gx.T @ wr
        lxx += weight * (gx.T @ gx)
        if not self.terminal:
            gu = data.Gu_view[rows]
            data.Lu_view[:] += gu.T @ wr
            data.Luu_view[:, :] += weight * (gu.T @ gu)
            data.Lxu_view[:, :] += weight * (gx.T @ gu)


class _Data(crocoddyl.DifferentialActionDataAbstract):
    def __init__(self, model: StancePushOff):
        crocoddyl.DifferentialActionDataAbstract.__init__(self, model)
        self.pin = model.model.createData()
        self.violation = np.zeros(model.ng)
        # views of Crocoddyl's own arrays, taken once (each attribute read makes a new one)
        self.g_view, self.Gx_view, self.Gu_view = self.g, self.Gx, self.Gu
        self.Lx_view, self.Lxx_view, self.Lu_view = self.Lx, self.Lxx, self.Lu
        self.Luu_view, self.Lxu_view, self.xout_view = self.Luu, self.Lxu, self.xout
        self.Fx_view, self.Fu_view = self.Fx, self.Fu
        # and of Pinocchio's (fixed in size: views stay valid), with M⁻¹'s symmetric copy
        pd = self.pin
        self.Minv_view, self.ddq_dq, self.ddq_dv, self.ddq = pd.Minv, pd.ddq_dq, pd.ddq_dv, pd.ddq
        self.minv = np.zeros_like(self.Minv_view)
        n = 2 * model.model.nv
        self.Gx_view[:n, :] = np.eye(n)  # the state's own rows: constant
