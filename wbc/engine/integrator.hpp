// struct Integrator: the simulator's step (sim/simulate.py's _Phase._rk4), RK4 of
// xdot = (v, aba(q, v, tau)) with the torque held; its Python face is wbc._core.Integrator.
#pragma once

#include <pinocchio/algorithm/aba.hpp>

#include "common.hpp"
#include "core.hpp"

#include <pybind11/eigen.h>

namespace {

// RK4 of xdot = (v, aba(q, v, tau)) on the stacked x = (q, v), torque held (sim/simulate.py)
struct Integrator {
  Core core;
  Vec x, y, k1, k2, k3, k4;
  int nq, nv;

  explicit Integrator(const ModelSpec &spec)
      : core(spec), nq(core.model.nq), nv(core.model.nv) {
    if (nq != nv) throw std::invalid_argument("RK4 on the stacked (q, v) needs nq == nv");
    x.resize(nq + nv), y.resize(nq + nv), k1.resize(nq + nv), k2.resize(nq + nv);
    k3.resize(nq + nv), k4.resize(nq + nv);
  }

  // ABA in Pinocchio's WORLD convention: the same accelerations as the LOCAL default of the
  // Python binding to rounding (1e-13 here), 15 % faster on these models
  void aba_into(const Vec &state, const CRef &tau, Vec &k) {
    k.head(nq) = state.tail(nv);
    k.tail(nv) = pinocchio::aba(core.model, core.data, state.head(nq), state.tail(nv), tau,
                                pinocchio::Convention::WORLD);
  }

  // classical RK4, torque held (tested against tests/reference/integrator.py)
  void rk4(const CRef &tau, double h, const double *a) {
    if (a) {
      k1.head(nq) = x.tail(nv);
      k1.tail(nv) = Eigen::Map<const Vec>(a, nv);
    } else {
      aba_into(x, tau, k1);
    }
    y = x + (0.5 * h) * k1;
    aba_into(y, tau, k2);
    y = x + (0.5 * h) * k2;
    aba_into(y, tau, k3);
    y = x + h * k3;
    aba_into(y, tau, k4);
    k2 += k3;
    k2 *= 2.0;
    k2 += k1;
    k2 += k4;
    k2 *= h / 6.0;
    k2 += x;
    x = k2;
  }

  py::tuple step(const CRef &q, const CRef &v, const CRef &tau, double h, int substeps,
                 const py::object &a_obj) {
    if (q.size() != nq || v.size() != nv || tau.size() != nv) throw BadState("shape");
    if (substeps < 1) throw std::invalid_argument("substeps >= 1");
    Vec a;
    const double *ap = nullptr;
    if (!a_obj.is_none()) {
      a = a_obj.cast<Vec>();
      if (a.size() != nv) throw BadState("shape of a");
      ap = a.data();
    }
    x.head(nq) = q;
    x.tail(nv) = v;
    const double hs = h / substeps;
    for (int i = 0; i < substeps; ++i) {
      rk4(tau, hs, ap);
      ap = nullptr;
    }
    return py::make_tuple(to_array(x.head(nq)), to_array(x.tail(nv)));
  }
};

}  // namespace
