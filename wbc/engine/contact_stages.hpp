// The contact stack's solve (tested against tests/reference/contact_python.py, stage 0 against
// its EqualityStage): stage 0, the equality-constrained optimum
// by one KKT solve (direct); else stage 1, ProxSuite with the hard tasks as equalities, on
// independent equality rows, its answer certified on its active face (faces.hpp,
// wbc/certify.py); else stage 2, the hard tasks relaxed into the objective. Members of
// ContactStack (contact_stack.hpp), defined here.
#pragma once

#include "contact_stack.hpp"
#include "faces.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <memory>

namespace {

inline int ContactStack::independent_rows() {
  if (n_eqs == 0) return 0;
  const Mat Ad = A;
  const Split sp = split(Ad);
  const int rank = int(sp.s.size());
  if (rank == n_eqs) return rank;
  const Vec x0 = solve_split(sp, b);
  const double tol = settings.hard_residual_factor * settings.eps_abs;
  if (!((Ad * x0 - b).cwiseAbs().maxCoeff() <= tol * std::max(1.0, b.cwiseAbs().maxCoeff())))
    return -1;
  A_ind = sp.s.asDiagonal() * sp.Vr.transpose();
  b_ind = sp.Ur.transpose() * b;
  return rank;
}

inline ContactStack::ReducedQP &ContactStack::reduced_qp(int rank) {
  ReducedQP &red = reduced[rank];
  if (!red.qp) {
    red.qp = std::make_unique<QP>(n, rank, n_in);
    red.qp2 = std::make_unique<QP>(n, rank, n_in);
    configure_qp(*red.qp, settings, false, tuned());
    configure_qp(*red.qp2, retry_settings, false, false);
  }
  return red;
}

// ProxSuite's answer solved again on its active face where KKT certifies it (faces.hpp,
// wbc/certify.py): exact and canonical instead of a point within ProxSuite's tolerance. False:
// no face certifies it (x left as ProxSuite's); true also with no inequality rows (the
// residuals, checked by the caller, are the whole certificate)
inline bool ContactStack::certify(const QPMat &Hs, const Vec &gs, int n_eq_rows,
                                  bool keep_face) {
  face_known = false;
  if (n_in == 0) return true;
  const Mat As = A.bottomRows(n_eq_rows);
  const Vec bs = b.tail(n_eq_rows);
  const Mat Hm = Hs, Cm = C;
  const double g_max = gs.size() ? gs.cwiseAbs().maxCoeff() : 0.0;
  const faces::FaceProblem p{Hm, gs, As, bs, Cm, l, u, settings.eps_abs, g_max};
  const bool certified = faces::certified_face(p, z_last, x);
  if (certified && keep_face && !tuned()) {
    faces::face_of(p, x, face_lo, face_up);
    face_known = true;
  }
  return certified;
}

// a wide QP: stage 1's answer on the last certified face, where it certifies (faces.hpp)
inline bool ContactStack::warm_face() {
  if (!face_known || tuned() || n_in == 0) return false;
  const Mat As = A, Hm = H, Cm = C;
  const double g_max = g.size() ? g.cwiseAbs().maxCoeff() : 0.0;
  const faces::FaceProblem p{Hm, g, As, b, Cm, l, u, settings.eps_abs, g_max};
  Vec w = x;
  if (!faces::face_answer(p, face_lo, face_up, w)) return false;
  x = w;
  faces::face_of(p, x, face_lo, face_up);  // the face it is on now (rows may have left it)
  return true;
}

// stage 2's objective: the hard tasks' rows weighted by hard_weight, all of it divided by
// hard_weight (the same minimizer): tests/reference/contact_python.py says why
inline void ContactStack::relax() {
  const auto At = A.topLeftCorner(n_task, nv);
  const double inv_w = 1.0 / hard_weight;
  Hr = H * inv_w;
  Hr.topLeftCorner(nv, nv).noalias() += At.transpose() * At;
  gr = g * inv_w;
  gr.head(nv).noalias() -= At.transpose() * b.head(n_task);
}

// whether every equality row is met to the tolerance (tests/reference/solver.py's ProxQPSolver.hard_rows_met)
inline bool ContactStack::hard_rows_met() {
  if (n_eqs == 0) return true;
  eq_res.noalias() = A * x;
  eq_res -= b;
  const double b_max = std::max(1.0, b.cwiseAbs().maxCoeff());
  return eq_res.cwiseAbs().maxCoeff() <= settings.hard_residual_factor * settings.eps_abs * b_max;
}

// stage 0: the equality-constrained optimum by one KKT solve; where it meets every limit it
// is the QP's answer (wbc/backends/contact_base.py's EqualityStage says why and when)
inline bool ContactStack::direct() {
  K.topLeftCorner(n, n) = H;
  K.topRightCorner(n, n_eqs) = A.transpose();
  K.bottomLeftCorner(n_eqs, n) = A;
  kkt_rhs.head(n) = -g;
  kkt_rhs.tail(n_eqs) = b;
  kkt_lu.compute(K);
  const auto pivots = kkt_lu.matrixLU().diagonal().cwiseAbs();
  if (!(pivots.minCoeff() >= pivot_ratio_min * pivots.maxCoeff())) return false;  // singular
  kkt_z = kkt_lu.solve(kkt_rhs);
  if (!kkt_z.allFinite()) return false;
  x = kkt_z.head(n);
  // certified by its residuals, as ProxSuite's answers are (a singular system fails them)
  kkt_dual.noalias() = H * x;
  kkt_dual += g;
  kkt_dual.noalias() += A.transpose() * kkt_z.tail(n_eqs);
  const double tol = settings.hard_residual_factor * settings.eps_abs;
  const double g_max = std::max(1.0, g.cwiseAbs().maxCoeff());
  if (!(kkt_dual.cwiseAbs().maxCoeff() <= tol * g_max) || !hard_rows_met()) return false;
  if (n_in == 0) return true;
  y.noalias() = C * x;
  const double eps = settings.eps_abs;
  for (int i = 0; i < n_in; ++i) {
    if (y[i] < l[i] - eps * std::max(1.0, std::abs(l[i])) ||
        y[i] > u[i] + eps * std::max(1.0, std::abs(u[i])))
      return false;
  }
  return true;
}

inline py::object ContactStack::solve_current(const double *params) {
  assemble(params);
  const auto start = std::chrono::steady_clock::now();
  pqp::QPSolverOutput raw = pqp::QPSolverOutput::PROXQP_SOLVED;
  int iterations = 0;
  SolveStatus status = SolveStatus::SOLVED;
  direct_answer = direct();
  face_answered = false;
  if (direct_answer) face_known = false;
  if (!direct_answer && !direct_only && warm_face()) {
    face_answered = true;
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count();
    return answer(status, raw, iterations, us);
  }
  if (direct_answer) {
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count();
    return answer(status, raw, iterations, us);
  }
  if (direct_only) {  // a strict stack's shortcut: the levels answer the rest (Python)
    x.setConstant(std::numeric_limits<double>::quiet_NaN());
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count();
    return answer(SolveStatus::LEAST_SQUARES, raw, iterations, us);
  }
  // stage 1 with the settings, then with ProxSuite's defaults (tests/reference/contact_python.py)
  // on independent equality rows (ContactPythonBackend._independent); none: inconsistent
  // A "solved" answer of the tuned settings that no face certifies is not taken: ProxSuite
  // has called a point short of the optimum solved (a bound met but its multiplier of the
  // wrong sign), depending on where its workspace lay in memory (docs/tolerances.md); the
  // retry answers, and where it cannot, that answer is kept (as it was before the retry)
  status = SolveStatus::LEAST_SQUARES;
  const int rank = independent_rows();
  bool kept = false;
  pqp::QPSolverOutput raw_kept = raw;
  int iterations_kept = 0;
  for (int attempt = 0; rank >= 0 && attempt < 2; ++attempt) {
    const bool tuned = attempt == 0 && this->tuned();
    status = SolveStatus::LEAST_SQUARES;
    bool ok;
    if (rank == n_eqs) {
      ok = run(tuned ? qp : qp2, tuned ? qp_ready : qp2_ready, tuned ? settings : retry_settings,
               n_eqs, H, g, raw, iterations, tuned);
    } else {
      ReducedQP &red = reduced_qp(rank);
      ok = run_rows(tuned ? *red.qp : *red.qp2, tuned ? red.ready : red.ready2,
                    tuned ? settings : retry_settings, A_ind, b_ind, H, g, raw, iterations,
                    tuned);
    }
    if (!ok) continue;
    if (hard_rows_met()) {
      if (certify(H, g, n_eqs, /*keep_face=*/true) || !tuned) {
        status = SolveStatus::SOLVED;
        break;
      }
      x_kept = x;
      raw_kept = raw;
      iterations_kept = iterations;
      kept = true;
    }
  }
  if (status != SolveStatus::SOLVED && kept) {
    x = x_kept;
    raw = raw_kept;
    iterations = iterations_kept;
    status = SolveStatus::SOLVED;
  }
  if (status != SolveStatus::SOLVED) {
    relax();
    // infeasible only when both settings fail (tests/reference/contact_python.py)
    if (!run(qp_r, qp_r_ready, relaxed_settings, n_phys, Hr, gr, raw, iterations, tuned()) &&
        !run(qp_r2, qp_r2_ready, relaxed_settings, n_phys, Hr, gr, raw, iterations, false))
      status = raw == pqp::QPSolverOutput::PROXQP_MAX_ITER_REACHED ? SolveStatus::NOT_CONVERGED
                                                                   : SolveStatus::INFEASIBLE;
    else
      certify(Hr, gr, n_phys);
  }
  const double solve_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
          .count();
  return answer(status, raw, iterations, solve_us);
}

}  // namespace
