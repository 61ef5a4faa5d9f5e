// The contact stack's strict levels (wbc/hqp.py's method, for levels of equality tasks over
// the limits; Python: wbc/backends/contact_strict.py, after stage 0): the equalities
// eliminated by SVDs (faces.hpp), a level's least-squares point where it keeps the limits,
// else the face the point is at (certified by the KKT conditions), else ProxSuite, polished.
// Members of ContactStack (contact_stack.hpp, with the levels' state), defined here.
#pragma once

#include "contact_stack.hpp"
#include "faces.hpp"

#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <tuple>
#include <utility>
#include <vector>

namespace {

inline void ContactStack::set_levels(const std::vector<std::vector<int>> &rows,
                                     const std::vector<Vec> &w, double damping, double fr) {
  if (rows.size() != w.size()) throw std::invalid_argument("levels: rows and weights differ");
  for (size_t k = 0; k < rows.size(); ++k) {
    if (Eigen::Index(rows[k].size()) != w[k].size())
      throw std::invalid_argument("levels: a level's rows and weights differ in length");
    for (int r : rows[k])
      if (r < 0 || r >= tb.n_rows) throw std::invalid_argument("levels: a row out of range");
  }
  lv_rows = rows;
  lv_w = w;
  const int k = (damping > 0.0 ? nv : 0) + (fr > 0.0 ? nf : 0);
  lv_extra = Mat::Zero(k, n);
  lv_extra_w = Vec(k);
  int r = 0;
  if (damping > 0.0)
    for (int i = 0; i < nv; ++i, ++r) lv_extra(r, i) = 1.0, lv_extra_w[r] = damping;
  if (fr > 0.0)
    for (int i = 0; i < nf; ++i, ++r) lv_extra(r, nv + i) = 1.0, lv_extra_w[r] = fr;
}

inline bool ContactStack::rows_within(const Mat &R, const Vec &lo, const Vec &up, const Vec &w,
                                      double eps) const {
  const Vec yw = R * w;
  for (Eigen::Index i = 0; i < yw.size(); ++i) {
    if (yw[i] < lo[i] - eps * std::max(1.0, std::abs(lo[i]))) return false;
    if (yw[i] > up[i] + eps * std::max(1.0, std::abs(up[i]))) return false;
  }
  return true;
}

// the least-squares point of |M w + f| with the marked rows at their bounds, nearest w_near
// along what stays free; false: the face is empty
inline bool ContactStack::face(const Mat &M, const Vec &f, const Mat &R, const Vec &lo,
                               const Vec &up, const std::vector<char> &at_lo,
                               const std::vector<char> &at_up, const Vec &w_near, Vec &w,
                               double m_scale, double r_scale) const {
  const int m = int(M.cols());
  std::vector<int> rl, ru;
  for (Eigen::Index i = 0; i < R.rows(); ++i) {
    if (at_lo[i]) rl.push_back(int(i));
    if (at_up[i]) ru.push_back(int(i));
  }
  const int k = int(rl.size() + ru.size());
  Mat Ra(k, m);
  Vec t(k);
  for (size_t i = 0; i < rl.size(); ++i) Ra.row(Eigen::Index(i)) = R.row(rl[i]), t[Eigen::Index(i)] = lo[rl[i]];
  for (size_t i = 0; i < ru.size(); ++i) {
    const Eigen::Index row = Eigen::Index(rl.size() + i);
    Ra.row(row) = R.row(ru[i]);
    t[row] = up[ru[i]];
  }
  Vec w0 = Vec::Zero(m);
  Mat N = Mat::Identity(m, m);
  if (k > 0) {
    const Split sr = split(Ra, r_scale);
    w0 = solve_split(sr, t);
    N = sr.Vn;
    if (!((Ra * w0 - t).cwiseAbs().maxCoeff() <= 1e-9 * std::max(1.0, t.cwiseAbs().maxCoeff())))
      return false;
  }
  w = w0;
  Mat K = N;
  if (M.rows() > 0 && N.cols() > 0) {
    const Split sg = split(M * N, m_scale);
    if (sg.s.size()) w = w0 - N * solve_split(sg, M * w0 + f);
    K = N * sg.Vn;
  }
  w += K * (K.transpose() * (w_near - w));
  return true;
}

// a level's answer polished on a candidate face, and whether the KKT conditions certify it
inline std::pair<Vec, bool> ContactStack::polish(const Mat &M, const Vec &f, const Mat &R,
                                                 const Vec &lo, const Vec &up, const Vec &w_qp,
                                                 const Vec *duals, double m_scale,
                                                 double r_scale) const {
  const Eigen::Index rows = R.rows();
  std::vector<std::pair<std::vector<char>, std::vector<char>>> candidates;
  if (duals != nullptr && duals->size() == rows) {
    const double th = 1e-9 * std::max(1.0, duals->cwiseAbs().maxCoeff());
    std::vector<char> a(rows), b(rows);
    for (Eigen::Index i = 0; i < rows; ++i)
      a[i] = (*duals)[i] < -th && std::isfinite(lo[i]), b[i] = (*duals)[i] > th && std::isfinite(up[i]);
    candidates.emplace_back(a, b);
  }
  {
    const Vec yq = R * w_qp;
    std::vector<char> a(rows), b(rows);
    for (Eigen::Index i = 0; i < rows; ++i) {
      a[i] = std::isfinite(lo[i]) && yq[i] - lo[i] <= kPolish * std::max(1.0, std::abs(lo[i]));
      b[i] = std::isfinite(up[i]) && up[i] - yq[i] <= kPolish * std::max(1.0, std::abs(up[i]));
    }
    candidates.emplace_back(a, b);
  }
  Vec fallback;
  bool have_fallback = false;
  const double scale = std::max(1.0, M.rows() ? (M.transpose() * f).cwiseAbs().maxCoeff() : 0.0);
  for (const auto &cand : candidates) {
    Vec w;
    if (!face(M, f, R, lo, up, cand.first, cand.second, w_qp, w, m_scale, r_scale)) continue;
    if (!rows_within(R, lo, up, w, kLevelEps)) continue;
    const Vec grad = M.transpose() * (M * w + f);
    std::vector<int> idx;
    std::vector<double> sign;
    for (Eigen::Index i = 0; i < rows; ++i) {
      if (cand.first[i]) idx.push_back(int(i)), sign.push_back(-1.0);
      if (cand.second[i]) idx.push_back(int(i)), sign.push_back(1.0);
    }
    Vec stationary = grad;
    if (!idx.empty()) {
      Mat push(M.cols(), Eigen::Index(idx.size()));
      for (size_t k = 0; k < idx.size(); ++k)
        push.col(Eigen::Index(k)) = sign[k] * R.row(idx[k]).transpose();
      const Vec nu = nnls(push, -grad);
      stationary += push * nu;
    }
    if (stationary.size() == 0 || stationary.cwiseAbs().maxCoeff() <= 1e-9 * scale)
      return {w, true};
    if (!have_fallback) fallback = w, have_fallback = true;
  }
  if (have_fallback) {
    const double obj = (M * fallback + f).squaredNorm();
    if (obj <= (M * w_qp + f).squaredNorm() + 1e-8 * std::max(1.0, obj)) return {fallback, false};
  }
  return {w_qp, false};
}

// the levels at the state of the last solve_current (whose stage 0 found no answer)
inline py::object ContactStack::solve_levels() {
  if (lv_rows.empty()) throw std::invalid_argument("set_levels first");
  const auto start = std::chrono::steady_clock::now();
  direct_answer = false;
  lv_residual.assign(lv_rows.size(), 0.0);
  lv_iterations.assign(lv_rows.size(), 0);
  lv_met.assign(lv_rows.size(), 0);
  const double tol = settings.hard_residual_factor * settings.eps_abs;
  const Mat E = A.bottomRows(n_phys);
  const Vec e = b.tail(n_phys);
  const Split se = split(E);
  Vec xk = solve_split(se, e);
  Mat Z = se.Vn;
  auto took = [&] {
    return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
        .count();
  };
  pqp::QPSolverOutput raw = pqp::QPSolverOutput::PROXQP_SOLVED;
  if (n_phys > 0 && !((E * xk - e).cwiseAbs().maxCoeff() <= tol * std::max(1.0, e.cwiseAbs().maxCoeff()))) {
    x = xk;
    return answer(SolveStatus::INFEASIBLE, pqp::QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE, 0, took());
  }
  bool feasible = false;
  int total = 0;
  const size_t last = lv_rows.size() - 1;
  for (size_t k = 0; k < lv_rows.size(); ++k) {
    const auto &rows = lv_rows[k];
    const int own = int(rows.size());
    const int extra = k == last ? int(lv_extra.rows()) : 0;
    Mat Ak = Mat::Zero(own + extra, n);
    Vec bk = Vec::Zero(own + extra), wk(own + extra);
    for (int i = 0; i < own; ++i) {
      Ak.row(i).head(nv) = tb.rows_A.row(rows[i]);
      bk[i] = tb.rows_b[rows[i]];
      wk[i] = lv_w[k][i];
    }
    if (extra) {
      Ak.bottomRows(extra) = lv_extra;
      wk.tail(extra) = lv_extra_w;
    }
    const Vec sw = wk.cwiseSqrt();
    const int dz = int(Z.cols());
    const Mat M = sw.asDiagonal() * (Ak * Z);
    const Vec r0 = sw.asDiagonal() * (Ak * xk - bk);
    const double m_scale = (sw.asDiagonal() * Ak).norm();  // before the projection
    const Split sm = split(M, m_scale);
    Vec z = dz ? Vec(-solve_split(sm, r0)) : Vec(0);
    Vec point = xk + Z * z;
    if (n_in > 0 && dz > 0 && !rows_within(C, l, u, point, kLevelEps)) {
      const Mat DZ = C * Z;
      const Vec Dx = C * xk;
      const Vec lo0 = l - Dx, up0 = u - Dx;
      bool done = false;
      if (feasible) {
        auto here = polish(M, r0, DZ, lo0, up0, Vec::Zero(dz), nullptr, m_scale, C.norm());
        if (here.second) z = here.first, done = true;
      }
      if (!done) {
        const QPMat Hz = M.transpose() * M;
        const Vec gz = M.transpose() * r0;
        Vec lo_z(n_in), up_z(n_in);
        bool solved = false;
        QP *used = nullptr;
        for (double margin : {kLevelEps, kPolish}) {
          for (int i = 0; i < n_in; ++i) {
            lo_z[i] = lo0[i] - margin * std::max(1.0, std::abs(l[i]));
            up_z[i] = up0[i] + margin * std::max(1.0, std::abs(u[i]));
            if (feasible) lo_z[i] = std::min(lo_z[i], 0.0), up_z[i] = std::max(up_z[i], 0.0);
          }
          for (bool tuned : {false, true}) {
            LevelQP &slot = lv_qps[std::make_tuple(int(k), dz, feasible, tuned)];
            if (!slot.qp) {
              slot.qp = std::make_unique<QP>(dz, 0, n_in);
              // the contact QP's settings (stage 1's tuned attempt has its iterations
              // bounded: wbc/backends/contact_base.py's first_stage_settings)
              SolverSettings s = relaxed_settings;
              s.eps_abs = std::max(settings.eps_abs, kLevelEps);
              if (feasible) s.eps_primal_inf = kFeasibleInf;
              configure_qp(*slot.qp, s, false, tuned);
            }
            QP &p = *slot.qp;
            const QPMat DZq = DZ;
            if (!slot.ready) {
              p.init(Hz, gz, proxsuite::nullopt, proxsuite::nullopt, DZq, lo_z, up_z, false);
              p.solve();
              p.settings.initial_guess = pqp::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
              slot.ready = true;
            } else {
              p.update(Hz, gz, proxsuite::nullopt, proxsuite::nullopt, DZq, lo_z, up_z);
              p.solve();
            }
            raw = p.results.info.status;
            const bool ok = (raw == pqp::QPSolverOutput::PROXQP_SOLVED ||
                             raw == pqp::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE) &&
                            p.results.x.allFinite();
            if (ok) {
              solved = true;
              used = &p;
              break;
            }
            slot.qp.reset();  // a failed iterate never warm-starts the next solve
            slot.ready = false;
          }
          if (solved) break;
        }
        if (!solved) {
          x = xk;
          return answer(SolveStatus::INFEASIBLE, raw, total, took());
        }
        lv_iterations[k] = int(used->results.info.iter);
        total += lv_iterations[k];
        const Vec duals = used->results.z;
        z = polish(M, r0, DZ, lo0, up0, used->results.x, &duals, m_scale, C.norm()).first;
      }
      point = xk + Z * z;
    }
    if (n_in > 0) feasible = true;
    const Vec res = Ak.topRows(own) * point - bk.head(own);
    lv_residual[k] = res.norm();
    const double b_scale = own ? std::max(1.0, bk.head(own).cwiseAbs().maxCoeff()) : 1.0;
    lv_met[k] = lv_residual[k] <= tol * b_scale ? 1 : 0;
    xk = point;
    Z = Z * sm.Vn;
  }
  x = xk;
  bool above = true;
  for (size_t k = 0; k < last; ++k) above = above && lv_met[k];
  return answer(above ? SolveStatus::SOLVED : SolveStatus::LEAST_SQUARES, raw, total, took());
}

}  // namespace
