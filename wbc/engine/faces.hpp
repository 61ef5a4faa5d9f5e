// Faces of a convex QP, for the compiled engine (wbc/engine/: contact_stages.hpp, levels.hpp):
// rank-revealing splits, the non-negative least squares of multipliers, and the certificate of
// a ProxSuite answer on its active face (wbc/certify.py says what and why; the two follow the
// same steps).
#pragma once

#include <Eigen/Dense>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace faces {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

constexpr double kRank = 1e-9;         // tests/reference/hqp_faces.py: RANK_TOLERANCE
constexpr double kFirm = 1e-3;  // a multiplier this share of the largest: its row stays active
constexpr double kActive = 1e-7;       // tests/reference/hqp_faces.py: POLISH_ACTIVE, tests/reference/certify.py: TIGHT
constexpr double kStationarity = 1e-9; // tests/reference/certify.py: STATIONARITY

// M = Ur diag(s) Vr^T with the rank decided by kRank (the null space Vn beside it)
struct Split {
  Mat Ur;
  Vec s;
  Mat Vr, Vn;
};

constexpr int kWide = 16;
constexpr unsigned kFull = Eigen::ComputeFullU | Eigen::ComputeFullV;

template <class SVD>
Split split_with(const SVD &svd, int cols, double scale) {
  Split out;
  const Vec &s = svd.singularValues();
  int rank = 0;
  const double top = s.size() ? std::max(s[0], scale) : 0.0;
  if (top > 0.0)
    for (int i = 0; i < s.size(); ++i) rank += s[i] > kRank * top ? 1 : 0;
  out.Ur = svd.matrixU().leftCols(rank);
  out.s = s.head(rank);
  out.Vr = svd.matrixV().leftCols(rank);
  out.Vn = svd.matrixV().rightCols(cols - rank);
  return out;
}

// the rank counts singular values above kRank * max(s_max, scale); scale: the size of the
// rows before a null-space projection (|A|_F of M = A Z), where rows the levels above fix
// project to rounding (tests/reference/hqp_faces.py's null_split)
inline Split split(const Mat &M, double scale = 0.0) {
  Split out;
  const int cols = int(M.cols());
  if (M.rows() == 0 || cols == 0) {
    out.Ur = Mat(M.rows(), 0);
    out.s = Vec(0);
    out.Vr = Mat(cols, 0);
    out.Vn = Mat::Identity(cols, cols);
    return out;
  }
  // Jacobi below kWide columns (the planar jumper's QPs: their results as before), the
  // divide-and-conquer SVD above (a humanoid's 50 and more: several times faster)
  if (cols < kWide) return split_with(Eigen::JacobiSVD<Mat>(M, kFull), cols, scale);
  return split_with(Eigen::BDCSVD<Mat>(M, kFull), cols, scale);
}

inline Vec solve_split(const Split &sp, const Vec &rhs) {  // the minimum-norm M w = rhs
  if (sp.s.size() == 0) return Vec::Zero(sp.Vr.rows());
  return sp.Vr * ((sp.Ur.transpose() * rhs).cwiseQuotient(sp.s));
}

// Lawson and Hanson's non-negative least squares: min |B v - c|, v >= 0
inline Vec nnls(const Mat &B, const Vec &c) {
  const int m = int(B.cols());
  Vec v = Vec::Zero(m);
  std::vector<char> in(m, 0);
  for (int outer = 0; outer < 3 * m + 3; ++outer) {
    const Vec grad = B.transpose() * (c - B * v);
    int j = -1;
    double best = 1e-12 * std::max(1.0, grad.cwiseAbs().maxCoeff());
    for (int i = 0; i < m; ++i)
      if (!in[i] && grad[i] > best) best = grad[i], j = i;
    if (j < 0) break;
    in[j] = 1;
    for (int inner = 0; inner < 3 * m + 3; ++inner) {
      std::vector<int> idx;
      for (int i = 0; i < m; ++i)
        if (in[i]) idx.push_back(i);
      Mat BP(B.rows(), Eigen::Index(idx.size()));
      for (size_t k = 0; k < idx.size(); ++k) BP.col(Eigen::Index(k)) = B.col(idx[k]);
      const Vec zP = BP.completeOrthogonalDecomposition().solve(c);
      if (zP.minCoeff() > 0.0) {
        v.setZero();
        for (size_t k = 0; k < idx.size(); ++k) v[idx[k]] = zP[Eigen::Index(k)];
        break;
      }
      double alpha = 1.0;
      for (size_t k = 0; k < idx.size(); ++k) {
        const double vi = v[idx[k]], zi = zP[Eigen::Index(k)];
        if (zi <= 0.0 && vi - zi > 0.0) alpha = std::min(alpha, vi / (vi - zi));
      }
      for (size_t k = 0; k < idx.size(); ++k)
        v[idx[k]] += alpha * (zP[Eigen::Index(k)] - v[idx[k]]);
      for (int i = 0; i < m; ++i)
        if (in[i] && v[i] <= 1e-15) in[i] = 0, v[i] = 0.0;
    }
  }
  return v;
}


// the minimum-norm minimizer of 1/2 x'Hx + g'x on E x = e; false: no such point (an empty face,
// an objective unbounded along a free direction) -- tests/reference/certify.py: face_optimum
inline bool face_optimum(const Mat &H, const Vec &g, const Mat &E, const Vec &e, Vec &x) {
  const Eigen::Index n = H.rows();
  Vec x0 = Vec::Zero(n);
  Mat Z = Mat::Identity(n, n);
  if (E.rows() > 0) {
    const Split se = split(E);
    x0 = solve_split(se, e);
    if (!((E * x0 - e).cwiseAbs().maxCoeff() <= 1e-9 * std::max(1.0, e.cwiseAbs().maxCoeff())))
      return false;
    Z = se.Vn;
  }
  if (Z.cols() == 0) {
    x = x0;
    return true;
  }
  const Mat Hz = Z.transpose() * H * Z;
  const Vec gz = Z.transpose() * (H * x0 + g);
  Eigen::SelfAdjointEigenSolver<Mat> eig(0.5 * (Hz + Hz.transpose()));
  const Vec &w = eig.eigenvalues();
  const Mat &V = eig.eigenvectors();
  const double top = std::max(w.cwiseAbs().maxCoeff(), H.norm());
  const Vec c = V.transpose() * gz;
  const double gz_max = std::max(1.0, gz.size() ? gz.cwiseAbs().maxCoeff() : 0.0);
  Vec dz = Vec::Zero(Z.cols());
  for (Eigen::Index i = 0; i < w.size(); ++i) {
    if (w[i] < -kRank * top) return false;
    if (w[i] > kRank * top)
      dz -= V.col(i) * (c[i] / w[i]);
    else if (std::abs(c[i]) > 1e-9 * gz_max)
      return false;
  }
  x = x0 + Z * dz;
  return true;
}

// the QP 1/2 x'Hx + g'x, A x = b, l <= C x <= u, whose face is tried
struct FaceProblem {
  const Mat &H;
  const Vec &g;
  const Mat &A;
  const Vec &b;
  const Mat &C;
  const Vec &l;
  const Vec &u;
  double eps;
  double g_max;
  Mat ZA;  // the null space of A (set by certified_face, once)
  // H positive definite (set by certified_face): the optimum is unique, so the first certified
  // face is the answer (no canonical step) and its multipliers, where a least-squares solve
  // gives them >= 0, need no NNLS
  bool unique = false;
};

enum class Face { CERTIFIED, EMPTY, RELEASE };

// a face's optimum and its certificate (tests/reference/certify.py: _face_kkt); RELEASE: the row to release
// in `release` (index into C, and whether its upper bound). Where CERTIFIED and `firm` is
// given, firm[i] says row i (of C) has a clearly positive multiplier (kFirm of the largest)
// at one of its bounds: releasing it cannot leave a certified face of no larger objective.
inline Face face_kkt(const FaceProblem &p, const std::vector<char> &at_lo,
                     const std::vector<char> &at_up, Vec &w,
                     std::pair<Eigen::Index, bool> &release,
                     std::vector<char> *firm = nullptr) {
  std::vector<Eigen::Index> lo_rows, up_rows;
  for (Eigen::Index i = 0; i < p.C.rows(); ++i) {
    if (at_lo[i]) lo_rows.push_back(i);
    if (at_up[i]) up_rows.push_back(i);
  }
  const Eigen::Index k = Eigen::Index(lo_rows.size() + up_rows.size());
  Mat E(p.A.rows() + k, p.H.cols());
  Vec e(p.A.rows() + k);
  E.topRows(p.A.rows()) = p.A;
  e.head(p.A.rows()) = p.b;
  Eigen::Index r = p.A.rows();
  for (Eigen::Index i : lo_rows) E.row(r) = p.C.row(i), e[r++] = p.l[i];
  for (Eigen::Index i : up_rows) E.row(r) = p.C.row(i), e[r++] = p.u[i];
  if (!face_optimum(p.H, p.g, E, e, w)) return Face::EMPTY;
  const Vec y = p.C * w;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    if (y[i] < p.l[i] - p.eps * std::max(1.0, std::abs(p.l[i]))) return Face::EMPTY;
    if (y[i] > p.u[i] + p.eps * std::max(1.0, std::abs(p.u[i]))) return Face::EMPTY;
  }
  // the bound whose multiplier is the most negative is released (none negative: no face)
  const auto release_most_negative = [&](const Vec &signed_nu) {
    Eigen::Index j = 0;
    if (!(signed_nu.minCoeff(&j) < 0.0)) return Face::EMPTY;
    release = j < Eigen::Index(lo_rows.size())
                  ? std::make_pair(lo_rows[j], false)
                  : std::make_pair(up_rows[j - Eigen::Index(lo_rows.size())], true);
    return Face::RELEASE;
  };
  const Vec grad = p.H * w + p.g;
  Mat push(p.H.cols(), k);  // multipliers >= 0 push off each bound
  Eigen::Index c = 0;
  for (Eigen::Index i : lo_rows) push.col(c++) = -p.C.row(i).transpose();
  for (Eigen::Index i : up_rows) push.col(c++) = p.C.row(i).transpose();
  Mat B = push;
  Vec rhs = -grad;
  if (p.A.rows() > 0) {  // A's free multipliers: the gradient on A's null space
    B = p.ZA.transpose() * push;
    rhs = -(p.ZA.transpose() * grad);
  }
  const double Hw = w.size() ? (p.H * w).cwiseAbs().maxCoeff() : 0.0;
  const double tol = kStationarity * std::max({1.0, p.g_max, Hw});
  const double rhs_max = rhs.size() ? rhs.cwiseAbs().maxCoeff() : 0.0;
  if (k == 0) return rhs_max <= tol ? Face::CERTIFIED : Face::EMPTY;
  Vec nu;
  if (p.unique && B.rows()) {  // the multipliers of a unique optimum: one least-squares solve
    const Eigen::CompleteOrthogonalDecomposition<Mat> cod(B);
    Vec ls = cod.solve(rhs);
    const bool met = (B * ls - rhs).cwiseAbs().maxCoeff() <= tol;
    if (met && ls.minCoeff() >= 0.0) {
      nu = std::move(ls);
    } else if (cod.rank() == k) {
      // independent bounds: the multipliers are ls or none at all, so no NNLS can certify
      // this face; release the most negative one, as below (the same decisions)
      return release_most_negative(ls);
    }
  }
  if (nu.size() == 0) nu = B.rows() ? nnls(B, rhs) : Vec(Vec::Zero(k));
  const Vec res = B * nu - rhs;
  if ((res.size() ? res.cwiseAbs().maxCoeff() : 0.0) <= tol) {
    if (firm) {
      firm->assign(size_t(p.C.rows()), 0);
      const double th = kFirm * std::max(1.0, nu.maxCoeff());
      Eigen::Index c2 = 0;
      for (Eigen::Index i : lo_rows) (*firm)[size_t(i)] |= nu[c2++] > th;
      for (Eigen::Index i : up_rows) (*firm)[size_t(i)] |= nu[c2++] > th;
    }
    return Face::CERTIFIED;
  }
  return release_most_negative(B.completeOrthogonalDecomposition().solve(rhs));
}

inline double objective(const Mat &H, const Vec &g, const Vec &x) {
  return 0.5 * x.dot(H * x) + g.dot(x);
}

// the rows within kActive of a bound at y
inline void tight(const Vec &y, const Vec &l, const Vec &u, std::vector<char> &at_lo,
                  std::vector<char> &at_up) {
  at_lo.assign(y.size(), 0);
  at_up.assign(y.size(), 0);
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    at_lo[i] = std::isfinite(l[i]) && std::abs(y[i] - l[i]) <= kActive * std::max(1.0, std::abs(l[i]));
    at_up[i] = std::isfinite(u[i]) && std::abs(u[i] - y[i]) <= kActive * std::max(1.0, std::abs(u[i]));
  }
}

// the certified point moved to the minimum-norm optimum on a face named by the point
// (tests/reference/certify.py: _canonical)
inline Vec canonical(const FaceProblem &p, const Vec &w, const std::vector<char> &face_lo,
                     const std::vector<char> &face_up, std::vector<char> firm) {
  std::vector<char> lo, up, firm2;
  tight(p.C * w, p.l, p.u, lo, up);
  Vec best = w, w2;
  std::pair<Eigen::Index, bool> rel;
  if (lo != face_lo || up != face_up) {
    if (face_kkt(p, lo, up, w2, rel, &firm2) == Face::CERTIFIED)
      best = w2, firm = firm2;
    else
      lo = face_lo, up = face_up;
  }
  const double best_f = objective(p.H, p.g, best);
  const double slack = 1e-12 * std::max(1.0, std::abs(best_f));
  // each row in turn released where the smaller face still certifies; not a row whose
  // multiplier is clearly positive (releasing it would leave its bound: a face solve spared)
  for (std::vector<char> *mask : {&lo, &up})
    for (size_t i = 0; i < mask->size(); ++i) {
      if (!(*mask)[i] || firm[i]) continue;
      (*mask)[i] = 0;
      if (face_kkt(p, lo, up, w2, rel) == Face::CERTIFIED &&
          objective(p.H, p.g, w2) <= best_f + slack)
        best = w2;
      else
        (*mask)[i] = 1;
    }
  return best;
}

// ProxSuite's answer x (multipliers z) solved again on its face where KKT certifies it
// (tests/reference/certify.py: certified_face); false: x is left as it is
// what every face solve of p needs once: the null space of A, and whether H is definite
inline void prepare(FaceProblem &p) {
  p.ZA = p.A.rows() > 0 ? split(p.A).Vn : Mat(Mat::Identity(p.H.rows(), p.H.rows()));
  // H >= a small share of its largest diagonal: positive definite, the optimum unique
  const Eigen::LLT<Mat> llt(p.H);
  const double top = p.H.rows() ? p.H.diagonal().cwiseAbs().maxCoeff() : 0.0;
  p.unique = llt.info() == Eigen::Success && top > 0.0 &&
             llt.matrixLLT().diagonal().minCoeff() > std::sqrt(1e-12 * top);
}

// the rows at a bound at x (the face an answer is on), into lo and up
inline void face_of(const FaceProblem &p, const Vec &x, std::vector<char> &lo,
                    std::vector<char> &up) {
  tight(p.C * x, p.l, p.u, lo, up);
}

// the optimum on a face guessed beforehand (the last tick's), where the KKT conditions certify
// it: the QP's answer without ProxSuite; false: that face is not this QP's (x left as it is)
inline bool face_answer(FaceProblem p, const std::vector<char> &lo, const std::vector<char> &up,
                        Vec &x) {
  if (p.C.rows() == 0 || Eigen::Index(lo.size()) != p.C.rows()) return false;
  prepare(p);
  Vec w;
  std::pair<Eigen::Index, bool> rel;
  if (face_kkt(p, lo, up, w, rel) != Face::CERTIFIED) return false;
  x = w;
  return true;
}

inline bool certified_face(FaceProblem p, const Vec &z, Vec &x) {
  if (p.C.rows() == 0) return false;
  prepare(p);
  const Eigen::Index m = p.C.rows();
  std::vector<std::pair<std::vector<char>, std::vector<char>>> candidates;
  if (z.size() == m) {
    const double th = 1e-9 * std::max(1.0, z.cwiseAbs().maxCoeff());
    std::vector<char> a(m), b(m);
    for (Eigen::Index i = 0; i < m; ++i)
      a[i] = std::isfinite(p.l[i]) && z[i] < -th, b[i] = std::isfinite(p.u[i]) && z[i] > th;
    candidates.emplace_back(a, b);
  }
  {
    const Vec y = p.C * x;
    std::vector<char> a(m), b(m);
    for (Eigen::Index i = 0; i < m; ++i) {
      a[i] = std::isfinite(p.l[i]) && y[i] - p.l[i] <= kActive * std::max(1.0, std::abs(p.l[i]));
      b[i] = std::isfinite(p.u[i]) && p.u[i] - y[i] <= kActive * std::max(1.0, std::abs(p.u[i]));
    }
    candidates.emplace_back(a, b);
  }
  for (auto &cand : candidates) {
    std::vector<char> lo = cand.first, up = cand.second;
    const long tries = 1 + std::count(lo.begin(), lo.end(), 1) + std::count(up.begin(), up.end(), 1);
    for (long t = 0; t < tries; ++t) {
      Vec w;
      std::pair<Eigen::Index, bool> rel;
      std::vector<char> firm;
      const Face f = face_kkt(p, lo, up, w, rel, &firm);
      if (f == Face::CERTIFIED) {
        x = p.unique ? w : canonical(p, w, lo, up, std::move(firm));
        return true;
      }
      if (f == Face::EMPTY) break;
      (rel.second ? up : lo)[rel.first] = 0;
    }
  }
  return false;
}

}  // namespace faces
