// struct Stack: a task stack solved as one ProxSuite dense QP over q'', the engine
// of wbc.QPController (its face: wbc/backends/compiled.py; its Python reference, for the tests:
// tests/reference/python.py).
#pragma once

#include "common.hpp"
#include "core.hpp"
#include "limits.hpp"
#include "solver.hpp"
#include "tasks.hpp"

#include <chrono>
#include <cmath>
#include <vector>

namespace {

struct Stack {
  Core core;
  TaskBlock tb;
  int nv, n_eq, n_in;
  QPMat C_in;  // the limits' rows, stacked (constant, but those of the varying limits)
  Vec l_in, u_in;
  struct VaryingLimit {
    int row, k;
    py::object fn;
  };
  std::vector<VaryingLimit> varying;  // the limits whose rows come from Python at each tick
  py::object on_update = py::none();  // callable(q, v) at each update: the Python state's
  QPMat A_eq;  // the hard rows, as ProxSuite takes them (column-major)
  Vec b_eq;
  SolverSettings settings;
  py::object statuses[4];  // the wbc.solver.SolveStatus members, in SolveStatus's order
  Vec x, tau, r;           // the last solve's answer
  pqp::dense::QP<double> qp, qp_ls;
  bool qp_ready = false, qp_ls_ready = false;

  Stack(const ModelSpec &model, std::vector<TaskSpec> task_list, int n_eq_, int n_var_,
        double damping, const SolverSettings &settings_, const std::vector<LimitSpec> &limits,
        const py::dict &status_members)
      : core(model), tb(core.model, std::move(task_list), n_eq_, n_var_, damping),
        nv(core.model.nv), n_eq(n_eq_), n_in(stacked_rows(limits)), settings(settings_),
        qp(nv, n_eq_, n_in), qp_ls(nv, n_eq_, n_in) {
    read_statuses(status_members, statuses);
    C_in = QPMat::Zero(n_in, nv);
    l_in = Vec::Zero(n_in);
    u_in = Vec::Zero(n_in);
    int r = 0;
    for (const auto &lim : limits) {
      const auto k = lim.C.rows();
      if (lim.C.cols() != nv || lim.l.size() != k || lim.u.size() != k)
        throw std::invalid_argument("limit rows: C (k, nv), l and u (k,) expected");
      C_in.middleRows(r, k) = lim.C;
      l_in.segment(r, k) = lim.l;
      u_in.segment(r, k) = lim.u;
      if (!lim.fn.is_none()) varying.push_back({r, int(k), lim.fn});
      r += int(k);
    }
    A_eq = QPMat::Zero(n_eq, nv);
    b_eq = Vec::Zero(n_eq);
    configure();
  }

  // wbc.solver.proxsuite_qp: the main QP with the settings' rho and mu_eq, the fallback
  // (primal infeasibility solving) with ProxSuite's defaults
  void configure() {
    configure_qp(qp, settings, false);
    configure_qp(qp_ls, settings, true);
  }

  // after a failed solve: new ProxSuite objects, built (cold) at the next solve, so that a
  // failed answer is never the next one's warm start (tests/reference/solver.py's ProxQPSolver.reset)
  void reset() {
    qp_ls = pqp::dense::QP<double>(nv, n_eq, n_in);
    qp_ls_ready = false;
    reset_main();
  }

  // the main QP alone, when the fallback answered (tests/reference/solver.py's ProxQPSolver.solve)
  void reset_main() {
    qp = pqp::dense::QP<double>(nv, n_eq, n_in);
    qp_ready = false;
    configure();
  }

  pqp::dense::QP<double> &solve_with(bool ls, bool h_changed, bool g_changed) {
    auto &p = ls ? qp_ls : qp;
    bool &ready = ls ? qp_ls_ready : qp_ready;
    A_eq = tb.rows_A.topRows(n_eq);
    b_eq = tb.rows_b.head(n_eq);
    const QPMat &A = A_eq, &H = tb.H;
    const Vec &b = b_eq, &g = tb.g;
    if (!ready) {
      if (n_in > 0)
        p.init(H, g, A, b, C_in, l_in, u_in);
      else
        p.init(H, g, A, b, proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt);
      p.solve();
      // warm start only once a previous result exists (ProxSuite 0.8 crashes otherwise)
      p.settings.initial_guess = pqp::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
      ready = true;
      return p;
    }
    using OM = proxsuite::optional<Eigen::Ref<const QPMat>>;
    using OV = proxsuite::optional<Eigen::Ref<const Vec>>;
    // constant limits: ProxSuite keeps C, l, u from init
    const bool vary = !varying.empty();
    p.update(h_changed ? OM(H) : OM(proxsuite::nullopt), g_changed ? OV(g) : OV(proxsuite::nullopt),
             A, b, vary ? OM(C_in) : OM(proxsuite::nullopt), vary ? OV(l_in) : OV(proxsuite::nullopt),
             vary ? OV(u_in) : OV(proxsuite::nullopt));
    p.solve();
    return p;
  }

  Vec q_now, v_now;

  void update(const CRef &q, const CRef &v) {
    core.update(q, v);
    q_now = q;
    v_now = v;
    if (!on_update.is_none()) on_update(to_array(q_now), to_array(v_now));
  }

  // status as wbc.solver: SOLVED, else LEAST_SQUARES (the fallback answered, or the hard rows
  // are not met to the tolerance), NOT_CONVERGED (iteration limit), INFEASIBLE
  py::object solve_current(const double *params) {
    auto [h_changed, g_changed] = tb.assemble(core, q_now, v_now, params);
    for (const auto &lim : varying) write_limit_rows(lim.fn, lim.row, lim.k, nv, C_in, l_in, u_in);
    const auto start = std::chrono::steady_clock::now();
    auto *p = &solve_with(false, h_changed, g_changed);
    auto raw = p->results.info.status;
    SolveStatus status = SolveStatus::SOLVED;
    if (raw != pqp::QPSolverOutput::PROXQP_SOLVED) {
      // the main QP's own iterate failed: it must not warm-start the next solve
      reset_main();
      p = &solve_with(true, true, true);
      raw = p->results.info.status;
      status = SolveStatus::LEAST_SQUARES;
    }
    const double solve_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count();
    x = p->results.x;
    r.noalias() = tb.rows_A * x;
    r -= tb.rows_b;
    const int iterations = int(p->results.info.iter);
    if ((raw != pqp::QPSolverOutput::PROXQP_SOLVED &&
         raw != pqp::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE) ||
        !std::isfinite(x.dot(core.zero_v))) {
      status = raw == pqp::QPSolverOutput::PROXQP_MAX_ITER_REACHED ? SolveStatus::NOT_CONVERGED
                                                                   : SolveStatus::INFEASIBLE;
      tau.setZero(nv);
      reset();
    } else {
      if (status == SolveStatus::SOLVED && n_eq > 0) {
        const double hard_res = r.head(n_eq).cwiseAbs().maxCoeff();
        const double b_max = std::max(1.0, tb.rows_b.head(n_eq).cwiseAbs().maxCoeff());
        if (hard_res > settings.hard_residual_factor * settings.eps_abs * b_max)
          status = SolveStatus::LEAST_SQUARES;
      }
      tau.noalias() = core.data.M * x;
      tau += core.data.nle;
    }
    PyObject *out = PyStructSequence_New(solution_type);
    if (!out) throw py::error_already_set();
    // SetItem steals the references
    PyStructSequence_SetItem(out, 0, to_array(x).release().ptr());
    PyStructSequence_SetItem(out, 1, to_array(tau).release().ptr());
    PyStructSequence_SetItem(out, 2, to_array(r).release().ptr());
    PyStructSequence_SetItem(out, 3, statuses[int(status)].inc_ref().ptr());
    PyStructSequence_SetItem(out, 4, status_str(int(raw)));
    PyStructSequence_SetItem(out, 5, PyLong_FromLong(iterations));
    PyStructSequence_SetItem(out, 6, PyFloat_FromDouble(solve_us));
    return py::reinterpret_steal<py::object>(out);
  }
};

}  // namespace
