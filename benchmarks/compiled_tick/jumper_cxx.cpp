// Compiled push-off control step of the jumper: an experiment that measures the floor a
// compiled tick would reach (benchmarks/compiled_tick/README.md); not part of the package.
//
// Reproduces, for the stance model (toe = revolute root joint about +y, nq = nv = 4):
//   sim.controllers.PushOffController(models, "com-zmp", "qp", profile, c1, c2, C1)
//   = wbc.QPController with hard tasks COM x, COM z, ZMP at the toe, Eq. 15 coupling as the
//     regularization (weight 1e-2), ProxSuite dense QP, eps_abs 1e-11, eps_rel 0, warm-started,
//   then tau = M qdd + nle; and one RK4 step of x = (q, v), xdot = (v, aba(q, v, tau)).
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <proxsuite/proxqp/dense/dense.hpp>

#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace py = pybind11;
namespace pqp = proxsuite::proxqp;
using Vec = Eigen::VectorXd;
using V4 = Eigen::Matrix<double, 4, 1>;
using QPMat = pqp::dense::Mat<double>;  // ProxSuite's (row-major) dense matrix

static constexpr double GRAVITY = 9.81;

static pinocchio::Model build_stance(const std::string &urdf, double toe_x) {
  pinocchio::Model model;
  pinocchio::urdf::buildModel(urdf, pinocchio::JointModelRY(), std::string("toe"), model);
  model.jointPlacements[1] =
      pinocchio::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(toe_x, 0.0, 0.0));
  model.gravity.linear(Eigen::Vector3d(0.0, 0.0, -GRAVITY));
  const std::vector<std::string> expect{"universe", "toe", "ankle", "knee", "hip"};
  if (model.names != expect) throw std::runtime_error("unexpected joint chain in " + urdf);
  if (!model.existFrame("heel")) throw std::runtime_error("frame 'heel' missing");
  if (model.nq != 4 || model.nv != 4) throw std::runtime_error("stance model must be nq=nv=4");
  return model;
}

struct PushOff {
  pinocchio::Model model;
  pinocchio::Data data;      // the controller's (RobotState's) data
  pinocchio::Data data_sim;  // the integrator's data (as _Phase has its own)
  double toe_x, C1, kp_x, kd_x, mass, gravity, eps_abs;
  int max_iter;
  // VerticalProfile
  double a3, a4, a5, T, end_jerk;
  // QP buffers: H (4x4), g (4), A (3x4), b (3)
  QPMat H, A;
  Vec g, b;
  Eigen::Matrix<double, 1, 4> coupling;  // e_knee - C1 e_ankle
  pqp::dense::QP<double> qp, qp_ls;
  bool qp_ready = false, qp_ls_ready = false;
  // outputs of the last tick
  V4 qdd, tau;
  int last_iter = 0;
  bool last_least_squares = false;
  int ankle_v, knee_v;

  PushOff(const std::string &urdf, double toe_x_, double C1_, std::vector<double> profile,
          double kp_x_, double kd_x_, double eps_abs_, int max_iter_)
      : model(build_stance(urdf, toe_x_)), data(model), data_sim(model), toe_x(toe_x_), C1(C1_),
        kp_x(kp_x_), kd_x(kd_x_), eps_abs(eps_abs_), max_iter(max_iter_), H(4, 4), A(3, 4),
        g(Vec::Zero(4)), b(Vec::Zero(3)), qp(4, 3, 0), qp_ls(4, 3, 0) {
    if (profile.size() != 5) throw std::invalid_argument("profile = (a3, a4, a5, T, end_jerk)");
    a3 = profile[0], a4 = profile[1], a5 = profile[2], T = profile[3], end_jerk = profile[4];
    mass = pinocchio::computeTotalMass(model);
    gravity = model.gravity.linear().norm();
    ankle_v = model.joints[model.getJointId("ankle")].idx_v();
    knee_v = model.joints[model.getJointId("knee")].idx_v();
    coupling.setZero();
    coupling(knee_v) = 1.0;
    coupling(ankle_v) = -C1;
    // only soft rows: the Eq. 15 coupling (constant), weight 1e-2; b_coupling = 0 -> g = 0
    H = 1e-2 * (coupling.transpose() * coupling);
    g.setZero();
    for (auto *p : {&qp, &qp_ls}) {
      p->settings.eps_abs = eps_abs;
      p->settings.eps_rel = 0.0;
      p->settings.max_iter = max_iter;
      p->settings.verbose = false;
    }
    qp.settings.primal_infeasibility_solving = false;
    // as wbc/qp.py since commit 33bd2cb: small proximal term and equality penalty for the main QP
    qp.settings.default_rho = 1e-9;
    qp.settings.default_mu_eq = 1e-8;
    qp_ls.settings.primal_infeasibility_solving = true;
  }

  double profile_acceleration(double t) const {
    if (t >= T) return -GRAVITY + end_jerk * (t - T);
    const double tau = std::max(t / T, 0.0);
    return (6 * a3 * tau + 12 * a4 * tau * tau + 20 * a5 * tau * tau * tau) / (T * T);
  }

  // RobotState.update + the three task rows; fills A, b
  void assemble(const V4 &q, const V4 &v, double zdd) {
    if (!q.allFinite() || !v.allFinite()) throw std::invalid_argument("q, v must be finite");
    pinocchio::computeAllTerms(model, data, q, v);
    // C++ computeAllTerms fills the upper triangle of M; mirror it (Python's binding does)
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose();
    const Eigen::Matrix<double, 6, 1> drift = data.dAg * v;  // centroidal drift
    const double inv_m = 1.0 / mass;
    const Eigen::Vector3d &c = data.com[0], &vc = data.vcom[0];
    // COM x (feed-forward 0 + PD towards the toe), COM z (profile), hard
    const double xdd = 0.0 + kp_x * (toe_x - c[0]) + kd_x * (0.0 - vc[0]);
    A.row(0) = data.Jcom.row(0);
    b[0] = xdd - drift[0] * inv_m;
    A.row(1) = data.Jcom.row(2);
    b[1] = zdd - drift[2] * inv_m;
    // ZMP at the toe (Eq. 6 / zmp_rows, axis x, ground height 0)
    const double s = 1.0 / (mass * gravity);
    const double off = c[0] - toe_x, zc = c[2];
    const double w0 = -zc * s, w2 = off * s, w4 = -s;
    A.row(2) = w0 * data.Ag.row(0) + w2 * data.Ag.row(2) + w4 * data.Ag.row(4);
    b[2] = -off - (w0 * drift[0] + w2 * drift[2] + w4 * drift[4]);
  }

  pqp::dense::QP<double> &solve_with(bool ls) {
    auto &p = ls ? qp_ls : qp;
    bool &ready = ls ? qp_ls_ready : qp_ready;
    if (!ready) {
      p.init(H, g, A, b, proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt);
      p.solve();
      p.settings.initial_guess = pqp::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
      ready = true;
      return p;
    }
    // H and g are constant for com-zmp (only constant-matrix soft rows): send A and b only
    if (ls)
      p.update(H, g, A, b, proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt);
    else
      p.update(proxsuite::nullopt, proxsuite::nullopt, A, b, proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt);
    p.solve();
    return p;
  }

  void tick_impl(const V4 &q, const V4 &v, double zdd) {
    assemble(q, v, zdd);
    auto *p = &solve_with(false);
    auto status = p->results.info.status;
    last_least_squares = false;
    if (status != pqp::QPSolverOutput::PROXQP_SOLVED) {
      p = &solve_with(true);
      status = p->results.info.status;
      last_least_squares = true;
    }
    qdd = p->results.x;
    if ((status != pqp::QPSolverOutput::PROXQP_SOLVED &&
         status != pqp::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE) ||
        !qdd.allFinite()) {
      if (status == pqp::QPSolverOutput::PROXQP_MAX_ITER_REACHED)
        throw std::runtime_error("QP not converged (max iter)");
      throw std::runtime_error("QP infeasible");
    }
    if (!last_least_squares) {  // hard residual check of QPController.solve_state
      const Eigen::Vector3d r = A * qdd - b;
      const double b_max = std::max(1.0, b.cwiseAbs().maxCoeff());
      if (r.cwiseAbs().maxCoeff() > 1e3 * eps_abs * b_max) last_least_squares = true;
    }
    last_iter = int(p->results.info.iter);
    tau.noalias() = data.M * qdd;
    tau += data.nle;
  }

  // one RK4 step of xdot = (v, aba(q, v, tau)) with tau held (_Phase._rk4)
  void rk4(const V4 &q, const V4 &v, const V4 &tq, double h, V4 &qn, V4 &vn) {
    using pinocchio::aba;
    const V4 k1q = v, k1v = aba(model, data_sim, q, v, tq);
    V4 yq = q + 0.5 * h * k1q, yv = v + 0.5 * h * k1v;
    const V4 k2q = yv, k2v = aba(model, data_sim, yq, yv, tq);
    yq = q + 0.5 * h * k2q, yv = v + 0.5 * h * k2v;
    const V4 k3q = yv, k3v = aba(model, data_sim, yq, yv, tq);
    yq = q + h * k3q, yv = v + h * k3v;
    const V4 k4q = yv, k4v = aba(model, data_sim, yq, yv, tq);
    qn = q + (h / 6.0) * (k1q + 2.0 * (k2q + k3q) + k4q);
    vn = v + (h / 6.0) * (k1v + 2.0 * (k2v + k3v) + k4v);
  }
};

PYBIND11_MODULE(jumper_cxx, m) {
  m.doc() = "Compiled push-off control step (com-zmp, qp) and RK4 stance step of the jumper";
  py::class_<PushOff>(m, "PushOff")
      .def(py::init<const std::string &, double, double, std::vector<double>, double, double,
                    double, int>(),
           py::arg("urdf"), py::arg("toe_x"), py::arg("C1"), py::arg("profile"),
           py::arg("kp_x") = 0.0, py::arg("kd_x") = 0.0, py::arg("eps_abs") = 1e-11,
           py::arg("max_iter") = 1000)
      .def(
          "tick",
          [](PushOff &s, const V4 &q, const V4 &v, double zdd) {
            s.tick_impl(q, v, zdd);
            return py::make_tuple(s.qdd, s.tau);
          },
          py::arg("q"), py::arg("v"), py::arg("zdd_ref"), "(qdd, tau) at (q, v), zdd reference")
      .def(
          "control",
          [](PushOff &s, const V4 &q, const V4 &v, double t) {
            s.tick_impl(q, v, s.profile_acceleration(t));
            return py::make_tuple(s.qdd, s.tau);
          },
          py::arg("q"), py::arg("v"), py::arg("t"), "PushOffController.__call__(q, v, t)")
      .def(
          "step",
          [](PushOff &s, const V4 &q, const V4 &v, double t, double h) {
            s.tick_impl(q, v, s.profile_acceleration(t));
            V4 qn, vn;
            s.rk4(q, v, s.tau, h, qn, vn);
            return py::make_tuple(qn, vn, s.qdd, s.tau);
          },
          py::arg("q"), py::arg("v"), py::arg("t"), py::arg("h") = 1e-3,
          "tick + one RK4 step: (q_next, v_next, qdd, tau)")
      .def(
          "run",
          [](PushOff &s, V4 q, V4 v, double t0, int n, double h) {
            // n steps in C++ (no Python per step); returns final (q, v) and the wall time [s]
            auto start = std::chrono::steady_clock::now();
            V4 qn, vn;
            for (int k = 0; k < n; ++k) {
              s.tick_impl(q, v, s.profile_acceleration(t0 + k * h));
              s.rk4(q, v, s.tau, h, qn, vn);
              q = qn, v = vn;
            }
            double el =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            return py::make_tuple(q, v, el);
          },
          py::arg("q"), py::arg("v"), py::arg("t0"), py::arg("n"), py::arg("h") = 1e-3)
      .def(
          "time_ticks",
          [](PushOff &s, const std::vector<V4> &qs, const std::vector<V4> &vs,
             const std::vector<double> &ts, int repeats) {
            // per-tick wall time measured in C++ over the given states: median of repeats [s]
            std::vector<double> out;
            for (int r = 0; r < repeats; ++r) {
              auto start = std::chrono::steady_clock::now();
              for (size_t i = 0; i < qs.size(); ++i)
                s.tick_impl(qs[i], vs[i], s.profile_acceleration(ts[i]));
              out.push_back(
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() /
                  double(qs.size()));
            }
            return out;
          })
      .def("rk4",
           [](PushOff &s, const V4 &q, const V4 &v, const V4 &tau, double h) {
             V4 qn, vn;
             s.rk4(q, v, tau, h, qn, vn);
             return py::make_tuple(qn, vn);
           })
      .def("profile_acceleration", &PushOff::profile_acceleration)
      .def("mass_matrix",
           [](PushOff &s, const V4 &q) {
             pinocchio::Data d(s.model);
             pinocchio::crba(s.model, d, q);
             d.M.triangularView<Eigen::StrictlyLower>() = d.M.transpose();
             return Eigen::MatrixXd(d.M);
           })
      .def("nle",
           [](PushOff &s, const V4 &q, const V4 &v) {
             pinocchio::Data d(s.model);
             return Eigen::VectorXd(pinocchio::nonLinearEffects(s.model, d, q, v));
           })
      .def("all_terms",
           [](PushOff &s, const V4 &q, const V4 &v) {
             s.assemble(q, v, 0.0);
             return py::make_tuple(Eigen::MatrixXd(s.data.M), Eigen::VectorXd(s.data.nle),
                                   Eigen::MatrixXd(s.A), Eigen::VectorXd(s.b));
           })
      .def("qp_info",
           [](PushOff &s) {
             const auto &i = s.qp.results.info;
             py::dict d;
             d["iter"] = i.iter;
             d["iter_ext"] = i.iter_ext;
             d["pri_res"] = i.pri_res;
             d["dua_res"] = i.dua_res;
             d["mu_eq"] = i.mu_eq;
             d["rho"] = i.rho;
             d["mu_updates"] = i.mu_updates;
             d["rho_updates"] = i.rho_updates;
             d["status"] = int(i.status);
             d["dense_backend"] = int(s.qp.which_dense_backend());
             return d;
           })
      .def_readonly("mass", &PushOff::mass)
      .def_readonly("last_iter", &PushOff::last_iter)
      .def_readonly("last_least_squares", &PushOff::last_least_squares)
      .def_property_readonly("nq", [](PushOff &s) { return s.model.nq; })
      .def_property_readonly("names", [](PushOff &s) { return s.model.names; });
}
