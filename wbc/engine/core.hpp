// struct Core: the model and one data, RobotState.update's quantities (wbc/state.py):
// computeAllTerms and the centroidal drift; the Python face of Core alone is wbc._core.Dynamics
// (bindings.cpp). feedback_tuple: a stack's update answer (com, com velocity, h_G).
#pragma once

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>

#include "common.hpp"
#include "model.hpp"

namespace {

// The model and one data: RobotState.update's quantities.
struct Core {
  bool drift_from_dag = true;  // before model: build_model sets it (members init in order)
  bool drift_from_forces = false;  // a model with a bias c_J: the drift from computeAllTerms
  Model model;
  Data data;
  double mass = 0.0, gravity = 0.0, inv_mass = 0.0;
  Vec zero_v, drift;  // drift: centroidal drift (6)
  Vec com_drift;      // (3)

  explicit Core(const ModelSpec &spec) : model(build_model(spec, drift_from_dag)), data(model) {
    mass = total_mass(model);
    gravity = model.gravity.linear().norm();
    inv_mass = 1.0 / mass;
    zero_v = Vec::Zero(model.nv);
    drift = Vec::Zero(6);
    com_drift = Vec::Zero(3);
  }

  void check(const CRef &q, const CRef &v) const {
    if (q.size() != model.nq || v.size() != model.nv) throw BadState("shape");
    if (!q.allFinite() || !v.allFinite()) throw BadState("not finite");
  }

  // computeAllTerms (+ the centroidal drift), M mirrored to both triangles
  void update(const CRef &q, const CRef &v) {
    check(q, v);
    pinocchio::computeAllTerms(model, data, q, v);
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose();
    if (drift_from_dag) {
      drift.noalias() = data.dAg * v;
    } else if (drift_from_forces) {
      // computeAllTerms' forces (Pinocchio's RNEA at zero q'', with gravity) summed at the root
      // and moved to the world origin: F = h_O' - (m g, c x m g). So, at the COM:
      // h_G' = (F_lin + m g, F_ang - c x F_lin), the computeCentroidalMomentumTimeVariation
      // of the other branch without its second pass over the model (the contact stack's use)
      Eigen::Vector3d f_lin = Eigen::Vector3d::Zero(), f_ang = Eigen::Vector3d::Zero();
      for (pinocchio::JointIndex i = 1; i < pinocchio::JointIndex(model.njoints); ++i) {
        if (model.parents[i] != 0) continue;
        const auto f = data.oMi[i].act(data.f[i]);
        f_lin += f.linear();
        f_ang += f.angular();
      }
      const Eigen::Vector3d &c = data.com[0];
      drift.head<3>() = f_lin + mass * model.gravity.linear();
      drift.tail<3>() = f_ang - c.cross(f_lin);
    } else {
      pinocchio::computeCentroidalMomentumTimeVariation(model, data, q, v, zero_v);
      drift = data.dhg.toVector();
    }
    com_drift = drift.head<3>() * inv_mass;
  }
};

py::tuple feedback_tuple(const Core &c) {
  const auto &com = c.data.com[0], &vcom = c.data.vcom[0];
  const auto hg = c.data.hg.toVector();
  return py::make_tuple(py::make_tuple(com[0], com[1], com[2]),
                        py::make_tuple(vcom[0], vcom[1], vcom[2]),
                        py::make_tuple(hg[0], hg[1], hg[2], hg[3], hg[4], hg[5]));
}

}  // namespace
