// The limits' rows l <= C x <= u (wbc/limits/): LimitSpec (constant rows, or a user's rows
// from fn), wbc.TorqueLimit's TorqueLimitSpec and wbc.JointRangeLimit's JointRangeLimitSpec
// (rows the contact stack computes), and the helpers that write and count those rows.
#pragma once

#include "common.hpp"
#include "user_rows.hpp"

#include <algorithm>
#include <variant>
#include <vector>

namespace {

// A limit's rows l <= C x <= u: constant (wbc.limits.Limit with constant = True), or, with fn,
// those of a limit whose rows vary (a user's wbc.Limit): fn() -> (C, l, u) at each tick, of the
// shape of the rows given at construction.
struct LimitSpec {
  Mat C;
  Vec l, u;
  py::object fn = py::none();
};

// a varying limit's rows written into C (rows row.., columns 0..width), l and u
template <class CMat>
void write_limit_rows(const py::object &fn, int row, int k, int width, CMat &C, Vec &l, Vec &u) {
  const py::tuple t = call_rows(fn, 3, "limit rows");
  const auto Ca = row_array(t[0], k, width, "limit rows C");
  const auto la = row_array(t[1], k, -1, "limit rows l");
  const auto ua = row_array(t[2], k, -1, "limit rows u");
  C.block(row, 0, k, width) = RowMap(Ca.data(), k, width);
  l.segment(row, k) = Eigen::Map<const Vec>(la.data(), k);
  u.segment(row, k) = Eigen::Map<const Vec>(ua.data(), k);
}

int stacked_rows(const std::vector<LimitSpec> &limits) {
  int n = 0;
  for (const auto &lim : limits) n += int(lim.C.rows());
  return n;
}

// wbc.TorqueLimit: |tau_j| <= bound_j for each actuated row, through the dynamics
struct TorqueLimitSpec {
  Vec bound;
};

// wbc.JointRangeLimit: the tighter of the position and the velocity barrier, per joint
struct JointRangeLimitSpec {
  std::vector<int> qidx, vidx;
  Vec lower, upper, vmax;
  double rate = 0.0;
};

// wbc.JointRangeLimit's bounds on one joint's q'' (and wbc.CoordinateBarrier's, one side): the
// tighter of the position barrier q'' <= k^2 (upper - q) - 2 k v (a critically damped approach
// that cannot overshoot) and the velocity barrier q'' <= k (vmax - v), the same below. The one
// formula: the contact stack's rows and the Python classes' rows (joint_range_bounds) use it.
inline void range_bounds(double k, double q, double v, double lower, double upper, double vmax,
                         double &lo, double &up) {
  up = std::min(k * k * (upper - q) - 2.0 * k * v, k * (vmax - v));
  lo = std::max(-k * k * (q - lower) - 2.0 * k * v, -k * (vmax + v));
}

// a limit of the contact stack: constant rows (width nv or nv + nf), torques or joint ranges
using ContactLimitSpec = std::variant<LimitSpec, TorqueLimitSpec, JointRangeLimitSpec>;

int limit_dim(const ContactLimitSpec &spec) {
  if (const auto *c = std::get_if<LimitSpec>(&spec)) return int(c->C.rows());
  if (const auto *t = std::get_if<TorqueLimitSpec>(&spec)) return int(t->bound.size());
  return int(std::get<JointRangeLimitSpec>(spec).qidx.size());
}

int limit_rows(const std::vector<ContactLimitSpec> &limits) {
  int n = 0;
  for (const auto &lim : limits) n += limit_dim(lim);
  return n;
}

}  // namespace
