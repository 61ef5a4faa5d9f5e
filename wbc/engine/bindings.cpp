// wbc._core: the compiled backend of wbc.QPController, of wbc.ContactQPController and of the
// simulator's RK4 step.
//
// Pinocchio is used header-only (no libpinocchio linked, no explicit template instantiation),
// ProxSuite is header-only: the module is coupled to the installed `pin` wheel only through
// the model description that Python exports (wbc/_compiled.py), never through its binary.
//
// The model is rebuilt from that description (joint types, parents, placements, inertias,
// armature, gravity): no URDF parsing here. The joint collection is reduced to the joints the
// description can name (revolute and prismatic about x, y, z, and a composite of those), which
// keeps the compile at a fraction of the default collection's time and memory.
//
// The task stack is QPController's one implementation (wbc/formulation.py's layout; ProxSuite
// warm-started, the least-squares fallback, the hard-residual check, Eq. 18 torques); its
// unoptimized Python reference, for the tests only, is tests/reference/python.py.
// The seam is typed: Python hands over a ModelSpec (JointSpec per joint), one TaskSpec per task
// (a TaskKind and its named fields), the SolverSettings defined once in wbc/solver.py and the
// layout of wbc/formulation.py; a solve returns a Solution with a SolveStatus. The per-tick task
// parameters are read in the order parameter_names(kind) declares, which is where Python reads
// that order from (wbc/backends/compiled.py).
//
// The inverse-dynamics QP x = (q'', f) of wbc.ContactQPController is a ContactStack: the same
// task rows (TaskBlock, shared with Stack), each contact's world-aligned Jacobian rows, drift
// and position from computeAllTerms' data (a contact goes over as its frame's parent joint and
// placement: the model description has no frames), the dynamics' unactuated rows, the contact
// rows, the limits' rows (torques and joint ranges computed here, constant rows given once),
// a KKT solve of the equality rows (the answer where no limit is active), else its two
// ProxSuite QPs (hard tasks as equalities; then, when that fails, weighted in the objective),
// (its Python reference, for the tests only: tests/reference/contact_python.py). Its answer is
// a ContactSolution.
//
// The engine's files (wbc/engine/), by concept; this file, the one translation unit, includes
// them all and holds the Python face (the PYBIND11_MODULE block):
//   common.hpp          shared names and types, BadState, to_array
//   model.hpp           the joint collection, JointSpec/ModelSpec, build_model
//   core.hpp            struct Core: the robot terms
//   user_rows.hpp       a user's Python task's or limit's rows, checked
//   limits.hpp          LimitSpec, TorqueLimitSpec, JointRangeLimitSpec, their rows
//   tasks.hpp           TaskKind, Parameter, TaskSpec, TaskBlock (the task rows)
//   solver.hpp          SolverSettings, statuses, configure_qp, the Solution structseqs
//   stack.hpp           struct Stack (wbc.QPController)
//   parameters.hpp      q and v from Python, ParameterSource/Reader, read_params
//   faces.hpp           faces of a convex QP: splits, NNLS, the certificate (wbc/certify.py)
//   contacts.hpp        ContactSpec: a contact's force and held rows, its parameters
//   contact_stack.hpp   struct ContactStack (wbc.ContactQPController): rows, stage run, answer
//   contact_stages.hpp  its solve: stage 0 (KKT), stage 1 and its certification, stage 2
//   levels.hpp          its strict levels
//   integrator.hpp      struct Integrator (the simulator's RK4 step)
//   bind_contact.hpp    the contact stack's Python face (called from this file's module)
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <proxsuite/proxqp/dense/dense.hpp>

#include <Eigen/LU>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>
#include <limits>
#include <map>
#include <tuple>
#include <vector>

#include "common.hpp"
#include "model.hpp"
#include "core.hpp"
#include "user_rows.hpp"
#include "limits.hpp"
#include "tasks.hpp"
#include "solver.hpp"
#include "stack.hpp"
#include "parameters.hpp"
#include "faces.hpp"
#include "contact_stack.hpp"
#include "contact_stages.hpp"
#include "levels.hpp"
#include "integrator.hpp"
#include "bind_contact.hpp"

// every name of the engine is in the unnamed namespace (common.hpp says why)
PYBIND11_MODULE(_core, m) {
  m.doc() = "Compiled backend of wbc.QPController, wbc.ContactQPController and the RK4 step";
  // the interface wbc/_compiled.py and wbc/backends/compiled.py expect (the specs, parameter layout,
  // result tuples); bump on any change so that a stale build is not used
  m.attr("API_VERSION") = 15;
  py::register_exception<BadState>(m, "BadState", PyExc_ValueError);

  py::class_<SubJointSpec>(m, "SubJointSpec", "A joint of a composite: type and placement")
      .def(py::init([](std::string type, Eigen::Matrix4d placement, Eigen::Vector3d axis) {
             return SubJointSpec{std::move(type), placement, axis};
           }),
           py::arg("type"), py::arg("placement"), py::arg("axis") = Eigen::Vector3d::Zero().eval())
      .def_readonly("type", &SubJointSpec::type)
      .def_readonly("placement", &SubJointSpec::placement);
  py::class_<JointSpec>(m, "JointSpec", "One joint of a model description and its body")
      .def(py::init([](int parent, std::string type, Eigen::Matrix4d placement, double mass,
                       Eigen::Vector3d lever, Eigen::Matrix3d inertia, std::string name,
                       std::vector<SubJointSpec> subjoints, Eigen::Vector3d axis) {
             return JointSpec{parent, std::move(type), placement,          mass, lever,
                              inertia, std::move(name), std::move(subjoints), axis};
           }),
           py::kw_only(), py::arg("parent"), py::arg("type"), py::arg("placement"),
           py::arg("mass"), py::arg("lever"), py::arg("inertia"), py::arg("name"),
           py::arg("subjoints") = std::vector<SubJointSpec>{},
           py::arg("axis") = Eigen::Vector3d::Zero().eval())
      .def_readonly("parent", &JointSpec::parent)
      .def_readonly("type", &JointSpec::type)
      .def_readonly("name", &JointSpec::name)
      .def_readonly("mass", &JointSpec::mass)
      .def_readonly("subjoints", &JointSpec::subjoints);
  py::class_<ModelSpec>(m, "ModelSpec", "A model description: joints, gravity, armature")
      .def(py::init([](std::vector<JointSpec> joints, Eigen::Vector3d gravity, Vec armature) {
             return ModelSpec{std::move(joints), gravity, std::move(armature)};
           }),
           py::kw_only(), py::arg("joints"), py::arg("gravity"), py::arg("armature"))
      .def_readonly("joints", &ModelSpec::joints)
      .def_readonly("gravity", &ModelSpec::gravity)
      .def_readonly("armature", &ModelSpec::armature);

  py::enum_<TaskKind>(m, "TaskKind", "The task kinds whose rows the compiled stack computes")
      .value("COM", TaskKind::COM)
      .value("ZMP", TaskKind::ZMP)
      .value("POSTURE", TaskKind::POSTURE)
      .value("CONSTANT", TaskKind::CONSTANT)
      .value("PYTHON", TaskKind::PYTHON)
      .value("FRAME", TaskKind::FRAME)
      .value("MOMENTUM", TaskKind::MOMENTUM)
      .value("JOINT", TaskKind::JOINT);
  py::class_<Parameter>(m, "Parameter", "A per-tick task parameter: its attribute name")
      .def_readonly("name", &Parameter::name)
      .def_readonly("per_row", &Parameter::per_row)
      .def_readonly("count", &Parameter::count);
  m.def("parameter_names", &parameter_names, py::arg("kind"),
        "The per-tick parameters of a kind, in the order the stack reads them");
  py::class_<TaskSpec>(m, "TaskSpec", "One task of a compiled stack")
      .def(py::init([](TaskKind kind, int dim, double weight, bool constant_matrix,
                       bool constant, int axis, std::vector<int> qidx, std::vector<int> vidx,
                       std::optional<Mat> A, std::optional<Vec> b, py::object fn,
                       std::vector<int> axes, int joint, int mode, Eigen::Matrix4d placement) {
             TaskSpec s;
             s.kind = kind, s.dim = dim, s.weight = weight;
             s.constant_matrix = constant_matrix, s.constant = constant, s.axis = axis;
             s.qidx = std::move(qidx), s.vidx = std::move(vidx);
             s.A = std::move(A), s.b = std::move(b), s.fn = std::move(fn);
             s.axes = std::move(axes), s.joint = joint, s.mode = mode, s.placement = placement;
             return s;
           }),
           py::kw_only(), py::arg("kind"), py::arg("dim"), py::arg("weight"),
           py::arg("constant_matrix"), py::arg("constant"), py::arg("axis") = 0,
           py::arg("qidx") = std::vector<int>{}, py::arg("vidx") = std::vector<int>{},
           py::arg("A") = py::none(), py::arg("b") = py::none(), py::arg("fn") = py::none(),
           py::arg("axes") = std::vector<int>{}, py::arg("joint") = 0, py::arg("mode") = 0,
           py::arg("placement") = Eigen::Matrix4d::Identity().eval())
      .def_readonly("kind", &TaskSpec::kind)
      .def_readonly("dim", &TaskSpec::dim)
      .def_readonly("weight", &TaskSpec::weight)
      .def_readonly("row", &TaskSpec::row)
      .def_readonly("param", &TaskSpec::param);
  py::class_<LimitSpec>(m, "LimitSpec",
                        "A limit's rows l <= C x <= u: constant, or fn() -> (C, l, u) per tick")
      .def(py::init([](Mat C, Vec l, Vec u, py::object fn) {
             if (!fn.is_none() && !PyCallable_Check(fn.ptr()))
               throw std::invalid_argument("limit: fn is a callable or None");
             return LimitSpec{std::move(C), std::move(l), std::move(u), std::move(fn)};
           }),
           py::kw_only(), py::arg("C"), py::arg("l"), py::arg("u"), py::arg("fn") = py::none());
  py::class_<SolverSettings>(m, "SolverSettings", "wbc.solver.SolverSettings, handed over")
      .def(py::init([](double eps_abs, int max_iter, double rho, double mu_eq, double factor,
                       double eps_dual_inf, double mu_in, double eps_primal_inf, double eps_rel) {
             return SolverSettings{eps_abs,      max_iter, rho,  mu_eq,         factor,
                                   eps_dual_inf, mu_in,    eps_primal_inf, eps_rel};
           }),
           py::kw_only(), py::arg("eps_abs"), py::arg("max_iter"), py::arg("rho"),
           py::arg("mu_eq"), py::arg("hard_residual_factor"), py::arg("eps_dual_inf"),
           py::arg("mu_in"), py::arg("eps_primal_inf"), py::arg("eps_rel"))
      .def_readonly("eps_abs", &SolverSettings::eps_abs)
      .def_readonly("max_iter", &SolverSettings::max_iter)
      .def_readonly("rho", &SolverSettings::rho)
      .def_readonly("mu_eq", &SolverSettings::mu_eq)
      .def_readonly("hard_residual_factor", &SolverSettings::hard_residual_factor)
      .def_readonly("eps_dual_inf", &SolverSettings::eps_dual_inf)
      .def_readonly("mu_in", &SolverSettings::mu_in)
      .def_readonly("eps_primal_inf", &SolverSettings::eps_primal_inf)
      .def_readonly("eps_rel", &SolverSettings::eps_rel);
  solution_type = PyStructSequence_NewType(&solution_desc);
  if (!solution_type) throw py::error_already_set();
  m.add_object("Solution", py::reinterpret_borrow<py::object>(
                               reinterpret_cast<PyObject *>(solution_type)));

  py::class_<Core>(m, "Dynamics", "The model rebuilt from a description; Pinocchio's terms")
      .def(py::init<const ModelSpec &>(), py::arg("model"))
      .def_property_readonly("nq", [](const Core &c) { return c.model.nq; })
      .def_property_readonly("nv", [](const Core &c) { return c.model.nv; })
      .def_property_readonly("mass", [](const Core &c) { return c.mass; })
      .def_property_readonly("idx_q",
                             [](const Core &c) {
                               std::vector<int> out;
                               for (std::size_t i = 1; i < c.model.joints.size(); ++i)
                                 out.push_back(int(c.model.joints[i].idx_q()));
                               return out;
                             })
      .def_property_readonly("idx_v",
                             [](const Core &c) {
                               std::vector<int> out;
                               for (std::size_t i = 1; i < c.model.joints.size(); ++i)
                                 out.push_back(int(c.model.joints[i].idx_v()));
                               return out;
                             })
      .def(
          "terms",
          [](Core &c, const CRef &q, const CRef &v) {
            c.update(q, v);
            const Data &d = c.data;
            py::dict out;
            out["M"] = Mat(d.M);
            out["nle"] = Vec(d.nle);
            out["com"] = Vec(d.com[0]);
            out["vcom"] = Vec(d.vcom[0]);
            out["Jcom"] = Mat(d.Jcom);
            out["Ag"] = Mat(d.Ag);
            out["drift"] = Vec(c.drift);
            out["dAg_v"] = Vec(d.dAg * v);
            out["hg"] = Vec(d.hg.toVector());
            return out;
          },
          py::arg("q"), py::arg("v"), "computeAllTerms and the centroidal drift, as a dict")
      .def(
          "aba",
          [](Core &c, const CRef &q, const CRef &v, const CRef &tau) {
            c.check(q, v);
            return Vec(pinocchio::aba(c.model, c.data, q, v, tau));
          },
          py::arg("q"), py::arg("v"), py::arg("tau"))
      .def(
          "rnea",
          [](Core &c, const CRef &q, const CRef &v, const CRef &a) {
            c.check(q, v);
            return Vec(pinocchio::rnea(c.model, c.data, q, v, a));
          },
          py::arg("q"), py::arg("v"), py::arg("a"))
      .def(
          "flight_controls",
          [](Core &c, const CRef &q, const CRef &v, const CRef &posture, double kp, double kd,
             int n_base, double range_rate, const CRef &lower, const CRef &upper,
             const CRef &vmax) {
            // sim.toe.controllers.FlightController: joint PD, each joint's acceleration kept
            // within wbc.JointRangeLimit's barrier (range_bounds at range_rate, the joints'
            // lower, upper and vmax; a rate of 0: none), base accelerations from the unactuated
            // rows H_bb qdd_b = -(H_bj qdd_j + h_b), torques. In flight the joints'
            // accelerations are free: the clamp is the QP's answer.
            const int nv = c.model.nv, nj = nv - n_base;
            c.check(q, v);
            if (n_base < 0 || n_base > nv || posture.size() != nj || c.model.nq != nv)
              throw BadState("shape");
            if (!(range_rate >= 0.0) || !std::isfinite(range_rate)) throw BadState("range_rate");
            Vec jq = kp * (posture - q.tail(nj)) - kd * v.tail(nj);
            if (range_rate > 0.0) {
              if (lower.size() != nj || upper.size() != nj || vmax.size() != nj)
                throw BadState("shape");
              for (int i = 0; i < nj; ++i) {
                const int k = n_base + i;
                double lo, up;
                range_bounds(range_rate, q[k], v[k], lower[i], upper[i], vmax[i], lo, up);
                jq[i] = std::min(std::max(jq[i], lo), up);
              }
            }
            pinocchio::computeAllTerms(c.model, c.data, q, v);
            Mat H = c.data.M;
            H.triangularView<Eigen::StrictlyLower>() = H.transpose();
            const Vec &h = c.data.nle;
            const Vec rhs = -(H.topRightCorner(n_base, nj) * jq + h.head(n_base));
            Vec qdd(nv);
            qdd.head(n_base) = H.topLeftCorner(n_base, n_base).partialPivLu().solve(rhs);
            qdd.tail(nj) = jq;
            Vec tau = Vec::Zero(nv);
            tau.tail(nj) = H.bottomRows(nj) * qdd + h.tail(nj);
            return py::make_tuple(to_array(qdd), to_array(tau));
          },
          py::arg("q"), py::arg("v"), py::arg("posture"), py::arg("kp"), py::arg("kd"),
          py::arg("n_base") = 3, py::arg("range_rate") = 0.0, py::arg("lower") = Vec(),
          py::arg("upper") = Vec(), py::arg("vmax") = Vec(),
          "flight (qdd, tau): joint PD within the joints' range barrier, base from the "
          "unactuated rows")
      .def(
          "crba",
          [](Core &c, const CRef &q) {
            c.check(q, c.zero_v);
            pinocchio::crba(c.model, c.data, q);
            Mat M = c.data.M;
            M.triangularView<Eigen::StrictlyLower>() = M.transpose();
            return M;
          },
          py::arg("q"));

  py::class_<ParameterSource>(m, "ParameterSource",
                              "Where one task's or contact's per-tick parameters are read")
      .def(py::init([](py::object obj, std::vector<py::object> fields, py::object mapping,
                       std::vector<py::object> keys, py::object point, int point_dim,
                       py::object array, int array_dim, py::object gather, int count) {
             return ParameterSource{std::move(obj),   std::move(fields), std::move(mapping),
                                    std::move(keys),  std::move(point),  point_dim,
                                    std::move(array), array_dim,         std::move(gather),
                                    count};
           }),
           py::kw_only(), py::arg("obj"), py::arg("fields"), py::arg("mapping") = py::none(),
           py::arg("keys") = std::vector<py::object>(), py::arg("point") = py::none(),
           py::arg("point_dim") = 0, py::arg("array") = py::none(), py::arg("array_dim") = 0,
           py::arg("gather"), py::arg("count"));
  py::class_<ParameterReader>(m, "ParameterReader",
                              "A stack's per-tick parameters, read from the objects that hold them")
      .def(py::init<std::vector<ParameterSource>>(), py::arg("sources"))
      .def_readonly("n", &ParameterReader::n)
      .def_readonly("fallbacks", &ParameterReader::fallbacks,
                    "reads that took a source's Python gather")
      .def_readonly("pending", &ParameterReader::pending,
                    "the last read: a point was None while its source's fields were not all 0")
      .def(
          "read",
          [](ParameterReader &r) {
            std::vector<double> buf(size_t(r.n));
            r.read(buf.data());
            return buf;
          },
          "the parameters now, as a list (what a stack's solve reads)");
  py::class_<Stack>(m, "Stack", "A task stack solved as one ProxSuite dense QP")
      .def(py::init<const ModelSpec &, std::vector<TaskSpec>, int, int, double,
                    const SolverSettings &, const std::vector<LimitSpec> &, const py::dict &>(),
           py::kw_only(), py::arg("model"), py::arg("tasks"), py::arg("n_eq"), py::arg("n_var"),
           py::arg("damping"), py::arg("settings"), py::arg("limits"), py::arg("statuses"))
      .def_property_readonly("n_params", [](const Stack &s) { return s.tb.n_params; })
      .def_readwrite("on_update", &Stack::on_update,
                     "None, or callable(q, v) at each update (the Python state of user rows)")
      .def_property_readonly("tasks", [](const Stack &s) { return s.tb.tasks; })
      .def(
          "solve",
          [](Stack &s, const InArray &q, const InArray &v, const py::handle &params) {
            thread_local std::vector<double> buf;
            read_parameters(params, buf, s.tb.n_params);
            s.update(vector_of(q, s.core.model.nq), vector_of(v, s.nv));
            return s.solve_current(buf.data());
          },
          py::arg("q"), py::arg("v"), py::arg("params"), "update at (q, v), solve: a Solution")
      .def(
          "update",
          [](Stack &s, const InArray &q, const InArray &v) {
            s.update(vector_of(q, s.core.model.nq), vector_of(v, s.nv));
            return feedback_tuple(s.core);
          },
          py::arg("q"), py::arg("v"), "update at (q, v): (com, com velocity, momentum h_G)")
      .def(
          "solve_current",
          [](Stack &s, const py::handle &params) {
            if (s.q_now.size() == 0) throw std::invalid_argument("update(q, v) first");
            thread_local std::vector<double> buf;
            read_parameters(params, buf, s.tb.n_params);
            return s.solve_current(buf.data());
          },
          py::arg("params"), "solve at the state of the last update")
      .def(
          "task_rows",
          [](Stack &s, const InArray &q, const InArray &v, const py::handle &params) {
            thread_local std::vector<double> buf;
            read_parameters(params, buf, s.tb.n_params);
            s.update(vector_of(q, s.core.model.nq), vector_of(v, s.nv));
            s.tb.assemble(s.core, s.q_now, s.v_now, buf.data());
            return py::make_tuple(Mat(s.tb.rows_A), Vec(s.tb.rows_b));
          },
          py::arg("q"), py::arg("v"), py::arg("params"),
          "the stacked task rows (A, b) at (q, v), without a solve: a built-in task's rows for "
          "its Python face (wbc/backends/rows.py)")
      .def("problem", [](const Stack &s) {
        py::dict out;  // wbc.formulation.QPProblem's fields
        out["H"] = Mat(s.tb.H);
        out["g"] = Vec(s.tb.g);
        out["A"] = Mat(s.tb.rows_A.topRows(s.n_eq));
        out["b"] = Vec(s.tb.rows_b.head(s.n_eq));
        if (s.n_in > 0) {
          out["C"] = Mat(s.C_in);
          out["l"] = Vec(s.l_in);
          out["u"] = Vec(s.u_in);
        }
        return out;
      });

  bind_contact_stack(m);  // bind_contact.hpp

  py::class_<Integrator>(m, "Integrator", "RK4 with ABA, torque held (the simulator's step)")
      .def(py::init<const ModelSpec &>(), py::arg("model"))
      .def("step", &Integrator::step, py::arg("q"), py::arg("v"), py::arg("tau"), py::arg("h"),
           py::arg("substeps"), py::arg("a") = py::none(),
           "substeps RK4 steps of h / substeps: (q, v)");
}
