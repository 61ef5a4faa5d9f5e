// struct ContactStack: the inverse-dynamics QP x = (q'', f), the engine of
// wbc.ContactQPController (its face: wbc/backends/contact_compiled.py; its Python reference, for
// the tests: tests/reference/contact_python.py). Here: the stack's members and construction
// (its contacts: contacts.hpp),
// update, the rows' assembly, one ProxSuite stage's run and the answer (a ContactSolution).
// Its solve is split by concept, as members defined in their own files:
//   contact_stages.hpp  stage 0 (one KKT solve), stage 1 on independent rows and its
//                       certification on the active face (faces.hpp), stage 2 relaxed
//   levels.hpp          strict levels (wbc/hqp.py's method; wbc/backends/contact_strict.py)
#pragma once

#include <pinocchio/algorithm/frames.hpp>

#include "common.hpp"
#include "contacts.hpp"
#include "core.hpp"
#include "faces.hpp"
#include "limits.hpp"
#include "solver.hpp"
#include "tasks.hpp"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <variant>
#include <vector>

namespace {

using faces::nnls;
using faces::solve_split;
using faces::split;
using faces::Split;

// -- the inverse-dynamics QP x = (q'', f) -----------------------------------------------------
// wbc.ContactQPController on a floating model, one tick per call: the robot terms (Core), each
// contact's world-aligned Jacobian rows, drift, position and velocity, the task rows
// (TaskBlock), the dynamics' unactuated rows, the contact rows, the limits' rows, then two
// ProxSuite QPs built once and warm-started (tests/reference/contact_python.py is the
// reference it is tested against): the first with the hard tasks as equalities, the second (when the first fails)
// with them in the objective, weighted by hard_weight, at the relaxed settings.

struct ContactStack {
  using J6Mat = Eigen::Matrix<double, 6, Eigen::Dynamic>;
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  using QP = pqp::dense::QP<double>;
  struct TorqueRows {
    int row;
    Vec bound;
  };
  struct RangeRows {
    int row;
    JointRangeLimitSpec spec;
  };

  Core core;
  TaskBlock tb;
  std::vector<ContactSpec> contacts;
  std::vector<int> unactuated, actuated;
  // nf force variables, n = nv + nf; equalities: n_task hard task rows, n_u dynamics rows,
  // n_c contact rows (n_phys = n_u + n_c: the second stage's), n_in limit rows
  int nv, nf, n, n_task, n_u, n_c, n_phys, n_eqs, n_in, n_params;
  double force_reg, hard_weight, active_tol;
  SolverSettings settings, retry_settings, relaxed_settings;
  // each stage with the settings, then (where that fails) with ProxSuite's defaults
  QP qp, qp2, qp_r, qp_r2;
  bool qp_ready = false, qp2_ready = false, qp_r_ready = false, qp_r2_ready = false;
  bool assembled_once = false;
  py::object statuses[4];
  std::vector<SE3> placements;
  std::vector<J6Mat> J6;    // each contact's LOCAL_WORLD_ALIGNED Jacobian
  Mat Jf;                   // (nf, nv) the rows each force acts through
  std::vector<Eigen::Vector3d> c_pos;   // each contact's position (world) [m]
  std::vector<Vector6> c_vel, c_acc;    // its LWA velocity and classical drift (q'' = 0), or
                                        // LOCAL velocity and spatial drift (a local contact)
  std::vector<Eigen::Matrix3d> c_rot;   // a local contact's R^T (world to its axes)
  QPMat H, Hr, A, C;        // both stages' matrices (stage 2: Hr, gr, the physics rows of A)
  Vec g, gr, b, l, u;
  std::vector<TorqueRows> torque;
  std::vector<RangeRows> ranges;
  struct VaryingRows {
    int row, k, width;
    py::object fn;
  };
  std::vector<VaryingRows> varying;   // the limits whose rows come from Python at each tick
  py::object on_update = py::none();  // callable(q, v) at each update: the Python state's
  std::vector<int> limit_start, limit_dim_;
  std::vector<py::object> limit_keys, contact_keys;  // the result's dict keys (names)
  std::vector<int> force_start;                       // each contact's first force row in x
  int moment_row = -1;  // x's row of the first force acting through the angular y row, or -1
  Vec q_now, v_now;
  Vec x, tau, r, eq_res, y, dyn;  // the last solve's answer and scratch
  Vec x_kept;  // stage 1's uncertified answer while its retry runs (contact_stages.hpp)
  // stage 0 (wbc/backends/contact_base.py's EqualityStage): the KKT system of the equality-
  // constrained QP, its factorization, answer and stationarity residual
  Mat K;
  Vec kkt_rhs, kkt_z, kkt_dual;
  Eigen::PartialPivLU<Mat> kkt_lu;
  double pivot_ratio_min = 0.0;
  bool direct_answer = false;  // the last answer is stage 0's
  // a wide QP (n >= faces::kWide): the face of the last certified stage-1 answer, tried first
  // at the next tick where stage 0 does not answer (consecutive ticks share their active rows)
  std::vector<char> face_lo, face_up;
  bool face_known = false, face_answered = false;
  Vec z_last;                  // the inequality multipliers of the stage that answered last

  ContactStack(const ModelSpec &model, std::vector<TaskSpec> task_list, int n_eq_, int n_var_,
               double damping, std::vector<ContactSpec> contacts_, std::vector<int> unactuated_,
               double force_regularization, double hard_weight_,
               const SolverSettings &settings_, const SolverSettings &retry_,
               const SolverSettings &relaxed_,
               const std::vector<ContactLimitSpec> &limits, double active_tolerance,
               const py::dict &status_members, const std::vector<std::string> &limit_names,
               const std::vector<std::string> &contact_names, double pivot_ratio_min_)
      : core(model), tb(core.model, std::move(task_list), n_eq_, n_var_, damping),
        contacts(std::move(contacts_)), unactuated(std::move(unactuated_)), nv(core.model.nv),
        nf(force_dim(contacts)), n(nv + nf), n_task(n_eq_), n_u(int(unactuated.size())),
        n_c(motion_dim(contacts)), n_phys(n_u + n_c), n_eqs(n_task + n_phys),
        n_in(limit_rows(limits)), n_params(tb.n_params + contact_parameters(contacts)),
        force_reg(force_regularization), hard_weight(hard_weight_),
        active_tol(active_tolerance), settings(settings_), retry_settings(retry_),
        relaxed_settings(relaxed_),
        qp(n, n_eqs, n_in), qp2(n, n_eqs, n_in), qp_r(n, n_phys, n_in),
        qp_r2(n, n_phys, n_in) {
    read_statuses(status_members, statuses);
    core.drift_from_forces = true;
    // a narrow QP's retry stops after as many outer iterations as its tuned attempt (each of
    // up to 1500 inner ones: wbc/backends/contact_base.py's FIRST_STAGE_ITERATIONS); a wide
    // QP's attempt (it has no tuned one) keeps the settings' limit
    if (tuned()) retry_settings.max_iter = std::min(retry_settings.max_iter, settings.max_iter);
    if (limit_names.size() != limits.size() || contact_names.size() != contacts.size())
      throw std::invalid_argument("limit_names, contact_names: one name per limit, per contact");
    for (const auto &name : limit_names) limit_keys.push_back(py::str(name));
    for (const auto &name : contact_names) contact_keys.push_back(py::str(name));
    for (int k = 0, row = nv; k < int(contacts.size()); ++k) {
      const auto &c = contacts[size_t(k)];
      check_rows(c.force_rows, "force rows");
      check_rows(c.motion_rows, "motion rows");
      force_start.push_back(row);
      for (size_t i = 0; i < c.force_rows.size(); ++i)
        if (c.force_rows[i] == 4 && moment_row < 0) moment_row = row + int(i);
      row += int(c.force_rows.size());
    }
    if (!(force_reg >= 0.0) || !(hard_weight > 0.0) || !(active_tol >= 0.0))
      throw std::invalid_argument("force_regularization >= 0, hard_weight > 0, tolerance >= 0");
    for (const auto &c : contacts) {
      if (c.joint < 0 || c.joint >= int(core.model.njoints))
        throw std::invalid_argument("contact: parent joint out of range");
      placements.push_back(se3_from(c.placement));
      J6.push_back(J6Mat::Zero(6, nv));
      c_pos.push_back(Eigen::Vector3d::Zero());
      c_vel.push_back(Vector6::Zero());
      c_acc.push_back(Vector6::Zero());
      c_rot.push_back(Eigen::Matrix3d::Identity());
    }
    std::vector<bool> is_unactuated(size_t(nv), false);
    for (int i : unactuated) {
      if (i < 0 || i >= nv || is_unactuated[size_t(i)])
        throw std::invalid_argument("unactuated rows: distinct velocity indices");
      is_unactuated[size_t(i)] = true;
    }
    for (int i = 0; i < nv; ++i)
      if (!is_unactuated[size_t(i)]) actuated.push_back(i);
    Jf = Mat::Zero(nf, nv);
    H = Hr = QPMat::Zero(n, n);
    for (int i = nv; i < n; ++i) H(i, i) = force_reg;
    g = gr = Vec::Zero(n);
    A = QPMat::Zero(n_eqs, n);
    b = Vec::Zero(n_eqs);
    C = QPMat::Zero(n_in, n);
    l = u = Vec::Zero(n_in);
    int row = 0;
    for (const auto &spec : limits) {
      const int k = limit_dim(spec);
      limit_start.push_back(row);
      limit_dim_.push_back(k);
      if (const auto *c = std::get_if<LimitSpec>(&spec)) {
        if ((c->C.cols() != nv && c->C.cols() != n) || c->l.size() != k || c->u.size() != k)
          throw std::invalid_argument("limit rows: C (k, nv or nv + nf), l and u (k,) expected");
        C.block(row, 0, k, c->C.cols()) = c->C;
        l.segment(row, k) = c->l;
        u.segment(row, k) = c->u;
        if (!c->fn.is_none()) varying.push_back({row, k, int(c->C.cols()), c->fn});
      } else if (const auto *t = std::get_if<TorqueLimitSpec>(&spec)) {
        if (k != int(actuated.size()))
          throw std::invalid_argument("torque limit: one bound per actuated row expected");
        torque.push_back({row, t->bound});
      } else {
        const auto &jr = std::get<JointRangeLimitSpec>(spec);
        if (int(jr.vidx.size()) != k || jr.lower.size() != k || jr.upper.size() != k ||
            jr.vmax.size() != k || !(jr.rate > 0.0))
          throw std::invalid_argument("joint range limit: one index and bound per row, rate > 0");
        for (int i = 0; i < k; ++i) {
          if (jr.qidx[i] < 0 || jr.qidx[i] >= core.model.nq || jr.vidx[i] < 0 || jr.vidx[i] >= nv)
            throw std::invalid_argument("joint range limit: joint index out of range");
          C(row + i, jr.vidx[i]) = 1.0;
        }
        ranges.push_back({row, jr});
      }
      row += k;
    }
    x = Vec::Zero(n);
    pivot_ratio_min = pivot_ratio_min_;
    K = Mat::Zero(n + n_eqs, n + n_eqs);
    kkt_rhs = kkt_z = Vec::Zero(n + n_eqs);
    kkt_dual = Vec::Zero(n);
    kkt_lu = Eigen::PartialPivLU<Mat>(n + n_eqs);
    tau = Vec::Zero(nv);
    r = Vec::Zero(tb.n_rows);
    eq_res = Vec::Zero(n_eqs);
    y = Vec::Zero(n_in);
    dyn = Vec::Zero(nv);
    configure_qp(qp, settings, false, tuned());
    configure_qp(qp2, retry_settings, false, /*tuned=*/false);
    configure_qp(qp_r, relaxed_settings, false, tuned());
    configure_qp(qp_r2, relaxed_settings, false, /*tuned=*/false);
  }

  // the settings' rho and mu (tuned on the planar jumper's QPs) for a QP of fewer than
  // faces::kWide variables; ProxSuite's defaults above (a humanoid's: measured on talos's
  // balance, about half the iterations)
  bool tuned() const { return n < faces::kWide; }

  // the robot terms, then each contact's Jacobian rows, drift, position and velocity
  // (wbc.ContactState.update), all from computeAllTerms' data: its joint Jacobians, placements,
  // velocities and accelerations at zero q''
  void update(const CRef &q, const CRef &v) {
    core.update(q, v);
    q_now = q;
    v_now = v;
    constexpr auto LWA = pinocchio::LOCAL_WORLD_ALIGNED;
    constexpr auto LOCAL = pinocchio::LOCAL;
    int fr = 0;
    for (size_t k = 0; k < contacts.size(); ++k) {
      const auto joint = pinocchio::JointIndex(contacts[k].joint);
      const SE3 &placement = placements[k];
      const Model &mo = core.model;
      const Data &da = core.data;
      if (contacts[k].local) {
        pinocchio::getFrameJacobian(mo, core.data, joint, placement, LOCAL, J6[k]);
        c_vel[k] = pinocchio::getFrameVelocity(mo, da, joint, placement, LOCAL).toVector();
        c_acc[k] = pinocchio::getFrameAcceleration(mo, da, joint, placement, LOCAL).toVector();
        c_rot[k] = (da.oMi[joint].rotation() * placement.rotation()).transpose();
      } else {
        pinocchio::getFrameJacobian(mo, core.data, joint, placement, LWA, J6[k]);
        c_vel[k] = pinocchio::getFrameVelocity(mo, da, joint, placement, LWA).toVector();
        c_acc[k] =
            pinocchio::getFrameClassicalAcceleration(mo, da, joint, placement, LWA).toVector();
      }
      c_pos[k] = da.oMi[joint].act(placement.translation());
      for (int row : contacts[k].force_rows) Jf.row(fr++) = J6[k].row(row);
    }
    if (!on_update.is_none()) on_update(to_array(q_now), to_array(v_now));
  }

  // both stages' rows at the last update, the tasks' and the contacts' parameters p
  void assemble(const double *p) {
    const auto [h_changed, g_changed] = tb.assemble(core, q_now, v_now, p);
    const bool first = !assembled_once;
    if (h_changed || first) H.topLeftCorner(nv, nv) = tb.H;
    if (g_changed || first) g.head(nv) = tb.g;
    A.topLeftCorner(n_task, nv) = tb.rows_A.topRows(n_task);
    b.head(n_task) = tb.rows_b.head(n_task);
    const Data &d = core.data;
    // M_u q'' - J_f,u^T f = -h_u
    for (int i = 0; i < n_u; ++i) {
      const int j = unactuated[size_t(i)];
      A.row(n_task + i).head(nv) = d.M.row(j);
      A.row(n_task + i).tail(nf) = -Jf.col(j).transpose();
      b[n_task + i] = -d.nle[j];
    }
    // J_c q'' = a_des - J_c' v, a_des = -kp (p - p_ref) - kd p' on a linear row, -kd w on an
    // angular one (0 with the default gains)
    const double *cp = p + tb.n_params;
    for (size_t k = 0, row = size_t(n_task + n_u); k < contacts.size(); ++k) {
      const auto &c = contacts[k];
      const double kp = cp[0], kd = cp[1];
      Eigen::Vector3d err = Eigen::Vector3d::Zero();  // p - p_ref, in the rows' axes
      if (kp != 0.0 && cp[2] != 0.0) {
        Eigen::Vector3d ref = c_pos[k];
        int li = 0;
        for (int m : c.motion_rows)
          if (m < 3) ref[m] = cp[3 + li++];
        err = c_pos[k] - ref;
        if (c.local) err = c_rot[k] * err;
      }
      for (int m : c.motion_rows) {
        A.row(Eigen::Index(row)).head(nv) = J6[k].row(m);
        const double des = (m < 3 ? -kp * err[m] : 0.0) - kd * c_vel[k][m];
        b[Eigen::Index(row++)] = des - c_acc[k][m];
      }
      cp += c.parameter_count();
    }
    // torques: -bound - S h <= S [M, -J_f^T] x <= bound - S h
    for (const auto &t : torque) {
      for (int i = 0; i < int(actuated.size()); ++i) {
        const int j = actuated[size_t(i)], row = t.row + i;
        C.row(row).head(nv) = d.M.row(j);
        C.row(row).tail(nf) = -Jf.col(j).transpose();
        l[row] = -t.bound[i] - d.nle[j];
        u[row] = t.bound[i] - d.nle[j];
      }
    }
    // joint ranges: the tighter of the position barrier and the velocity barrier
    for (const auto &rg : ranges) {
      const auto &s = rg.spec;
      const double k = s.rate;
      for (int i = 0; i < int(s.qidx.size()); ++i) {
        const double qi = q_now[s.qidx[size_t(i)]], vi = v_now[s.vidx[size_t(i)]];
        range_bounds(k, qi, vi, s.lower[i], s.upper[i], s.vmax[i], l[rg.row + i], u[rg.row + i]);
      }
    }
    for (const auto &lim : varying) write_limit_rows(lim.fn, lim.row, lim.k, lim.width, C, l, u);
    assembled_once = true;
  }

  // one stage: build (cold) or update and warm-start, solve; the answer into x. A failed
  // stage's object is rebuilt cold at its next solve (tests/reference/solver.py's ProxQPSolver.reset). Returns
  // whether it solved (ProxSuite solved, finite answer), with its raw status and iterations.
  // Without Ruiz equilibration; tuned: the settings' rho and mu, else ProxSuite's defaults
  // (tests/reference/contact_python.py says what was measured).
  bool run(QP &p, bool &ready, const SolverSettings &s, int n_eq_rows, const QPMat &Hs,
           const Vec &gs, pqp::QPSolverOutput &raw, int &iterations, bool tuned) {
    return run_rows(p, ready, s, A.bottomRows(n_eq_rows), b.tail(n_eq_rows), Hs, gs, raw,
                    iterations, tuned);
  }

  bool run_rows(QP &p, bool &ready, const SolverSettings &s, const Eigen::Ref<const QPMat> &As,
                const Eigen::Ref<const Vec> &bs, const QPMat &Hs, const Vec &gs,
                pqp::QPSolverOutput &raw, int &iterations, bool tuned) {
    const int n_eq_rows = int(As.rows());
    using OM = proxsuite::optional<Eigen::Ref<const QPMat>>;
    using OV = proxsuite::optional<Eigen::Ref<const Vec>>;
    const OM Cs = n_in > 0 ? OM(C) : OM(proxsuite::nullopt);
    const OV ls = n_in > 0 ? OV(l) : OV(proxsuite::nullopt);
    const OV us = n_in > 0 ? OV(u) : OV(proxsuite::nullopt);
    if (!ready) {
      p.init(Hs, gs, As, bs, Cs, ls, us, /*compute_preconditioner=*/false);
      p.solve();
      // warm start only once a previous result exists (ProxSuite 0.8 crashes otherwise); a
      // wide QP starts from its equality-constrained point instead: between two of its
      // ProxSuite solves, ticks answered by stage 0 or the last face leave that result stale
      // (talos's push: 10017 iterations warm, 26 cold on the same tick)
      if (this->tuned())
        p.settings.initial_guess = pqp::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
      ready = true;
    } else {
      p.update(Hs, gs, As, bs, Cs, ls, us);
      p.solve();
    }
    raw = p.results.info.status;
    iterations = int(p.results.info.iter);
    x = p.results.x;
    z_last = p.results.z;
    const bool ok = (raw == pqp::QPSolverOutput::PROXQP_SOLVED ||
                     raw == pqp::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE) &&
                    std::isfinite(x.dot(x * 0.0));
    if (!ok) {
      p = QP(n, n_eq_rows, n_in);
      ready = false;
      configure_qp(p, s, false, tuned);
    }
    return ok;
  }

  // -- the stages' solve, defined in contact_stages.hpp
  // stage 1's equality rows reduced to independent ones (an SVD: diag(s) V^T x = U^T b, the
  // same points), in A_ind, b_ind; returns their rank, n_eqs where they are independent
  // (A_ind unused), -1 where they are inconsistent
  struct ReducedQP {
    std::unique_ptr<QP> qp, qp2;
    bool ready = false, ready2 = false;
  };
  std::map<int, ReducedQP> reduced;
  QPMat A_ind;
  Vec b_ind;

  int independent_rows();
  ReducedQP &reduced_qp(int rank);
  bool certify(const QPMat &Hs, const Vec &gs, int n_eq_rows, bool keep_face = false);
  bool warm_face();
  void relax();
  bool hard_rows_met();

  // -- the strict levels, defined in levels.hpp
  // ---- strict levels (wbc/hqp.py's method, for levels of equality tasks over the limits):
  // the equalities eliminated by SVDs, a level's least-squares point where it keeps the limits,
  // else the face the point is at (certified by the KKT conditions), else ProxSuite, polished
  struct LevelQP {
    std::unique_ptr<QP> qp;
    bool ready = false;
  };
  std::vector<std::vector<int>> lv_rows;
  std::vector<Vec> lv_w;
  Mat lv_extra;  // the last level's damping and force-regularization rows (identity rows)
  Vec lv_extra_w;
  std::map<std::tuple<int, int, bool, bool>, LevelQP> lv_qps;
  std::vector<double> lv_residual;
  std::vector<int> lv_iterations, lv_met;
  static constexpr double kLevelEps = 1e-9, kPolish = 1e-7, kFeasibleInf = 1e-14;

  void set_levels(const std::vector<std::vector<int>> &rows, const std::vector<Vec> &w,
                  double damping, double fr);
  bool rows_within(const Mat &R, const Vec &lo, const Vec &up, const Vec &w, double eps) const;
  bool face(const Mat &M, const Vec &f, const Mat &R, const Vec &lo, const Vec &up,
            const std::vector<char> &at_lo, const std::vector<char> &at_up, const Vec &w_near,
            Vec &w, double m_scale, double r_scale) const;
  std::pair<Vec, bool> polish(const Mat &M, const Vec &f, const Mat &R, const Vec &lo,
                              const Vec &up, const Vec &w_qp, const Vec *duals, double m_scale,
                              double r_scale) const;
  py::object solve_levels();

  bool direct_only = false;  // stage 0 alone (wbc/backends/contact_strict.py)

  // stage 0, and the solve of the stages (contact_stages.hpp)
  bool direct();
  py::object solve_current(const double *params);

  // the result's terms at x: task residual, torques, dynamics residual, limit rows' activity
  py::object answer(SolveStatus status, pqp::QPSolverOutput raw, int iterations, double us) {
    const Data &d = core.data;
    const auto qdd = x.head(nv);
    const auto f = x.tail(nf);
    r.noalias() = tb.rows_A * qdd;
    r -= tb.rows_b;
    tau.setZero();
    for (int j : actuated) tau[j] = d.M.row(j).dot(qdd) - Jf.col(j).dot(f) + d.nle[j];
    dyn.noalias() = d.M * qdd;
    dyn += d.nle;
    dyn -= tau;
    dyn.noalias() -= Jf.transpose() * f;
    const double dyn_res = nv > 0 ? dyn.cwiseAbs().maxCoeff() : 0.0;
    double violation = 0.0;
    PyObject *active = PyTuple_New(Py_ssize_t(limit_start.size()));
    if (!active) throw py::error_already_set();
    if (n_in > 0) y.noalias() = C * x;
    for (size_t k = 0; k < limit_start.size(); ++k) {
      long count = 0;
      for (int i = limit_start[k]; i < limit_start[k] + limit_dim_[k]; ++i) {
        // wbc.contact_qp's _at_bound, on either side
        const bool at_l = std::isfinite(l[i]) &&
                          y[i] - l[i] <= active_tol * std::max(1.0, std::abs(l[i]));
        const bool at_u = std::isfinite(u[i]) &&
                          u[i] - y[i] <= active_tol * std::max(1.0, std::abs(u[i]));
        count += (at_l || at_u) ? 1 : 0;
        violation = std::max(violation, std::max(l[i] - y[i], y[i] - u[i]));
      }
      PyTuple_SET_ITEM(active, Py_ssize_t(k), PyLong_FromLong(count));
    }
    PyObject *out = PyStructSequence_New(contact_solution_type);
    if (!out) {
      Py_DECREF(active);
      throw py::error_already_set();
    }
    PyStructSequence_SetItem(out, 0, to_array(x).release().ptr());
    PyStructSequence_SetItem(out, 1, to_array(tau).release().ptr());
    PyStructSequence_SetItem(out, 2, to_array(r).release().ptr());
    PyStructSequence_SetItem(out, 3, statuses[int(status)].inc_ref().ptr());
    PyStructSequence_SetItem(out, 4,
                             direct_answer   ? kkt_status()
                             : face_answered ? face_status()
                                             : status_str(int(raw)));
    PyStructSequence_SetItem(out, 5, PyLong_FromLong(iterations));
    PyStructSequence_SetItem(out, 6, PyFloat_FromDouble(us));
    PyStructSequence_SetItem(out, 7, active);
    PyStructSequence_SetItem(out, 8, PyFloat_FromDouble(violation));
    PyStructSequence_SetItem(out, 9, PyFloat_FromDouble(dyn_res));
    PyStructSequence_SetItem(out, 10, to_array(Vec(qdd)).release().ptr());
    py::dict forces, by_name;
    for (size_t k = 0; k < contacts.size(); ++k)
      forces[contact_keys[k]] =
          to_array(Vec(x.segment(force_start[k], Eigen::Index(contacts[k].force_rows.size()))));
    for (size_t k = 0; k < limit_keys.size(); ++k)
      by_name[limit_keys[k]] = py::reinterpret_borrow<py::object>(PyTuple_GET_ITEM(active, Py_ssize_t(k)));
    PyStructSequence_SetItem(out, 11, forces.release().ptr());
    PyStructSequence_SetItem(out, 12, by_name.release().ptr());
    PyStructSequence_SetItem(out, 13, PyFloat_FromDouble(moment_row < 0 ? 0.0 : x[moment_row]));
    const auto &com = d.com[0], &vcom = d.vcom[0];
    PyStructSequence_SetItem(out, 14, py::make_tuple(com[0], com[1], com[2]).release().ptr());
    PyStructSequence_SetItem(out, 15, py::make_tuple(vcom[0], vcom[1], vcom[2]).release().ptr());
    return py::reinterpret_steal<py::object>(out);
  }
};

}  // namespace
