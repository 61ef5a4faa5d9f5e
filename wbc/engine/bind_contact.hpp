// The Python face of the contact stack (wbc.ContactQPController's engine): ContactSpec, the
// contact parameter names, the limits' specs, ContactSolution and ContactStack. bindings.cpp,
// the one translation unit, includes this after every header and calls bind_contact_stack.
#pragma once

#include "common.hpp"
#include "contact_stack.hpp"
#include "contact_stages.hpp"
#include "levels.hpp"
#include "limits.hpp"
#include "parameters.hpp"
#include "solver.hpp"

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

namespace {

void bind_contact_stack(py::module_ &m) {
  py::class_<ContactSpec>(m, "ContactSpec",
                          "A contact: its frame's parent joint and placement, the rows of the "
                          "frame's 6-D world-aligned Jacobian its force acts through and holds")
      .def(py::init([](int joint, Eigen::Matrix4d placement, std::vector<int> force_rows,
                       std::vector<int> motion_rows, bool local) {
             return ContactSpec{joint, placement, std::move(force_rows), std::move(motion_rows),
                                local};
           }),
           py::kw_only(), py::arg("joint"), py::arg("placement"), py::arg("force_rows"),
           py::arg("motion_rows"), py::arg("local") = false)
      .def_readonly("local", &ContactSpec::local)
      .def_readonly("joint", &ContactSpec::joint)
      .def_readonly("placement", &ContactSpec::placement)
      .def_readonly("force_rows", &ContactSpec::force_rows)
      .def_readonly("motion_rows", &ContactSpec::motion_rows);
  m.def("contact_parameter_names", &contact_parameter_names,
        "The per-tick parameters of a contact, in the order the contact stack reads them");
  m.def(
      "joint_range_bounds",
      [](double rate, const InArray &q, const InArray &v, const InArray &lower,
         const InArray &upper, const InArray &vmax) {
        const auto n = q.ndim() == 1 ? q.shape(0) : -1;
        if (n < 0) throw std::invalid_argument("joint_range_bounds: 1-D arrays expected");
        const auto Q = vector_of(q, n), V = vector_of(v, n), L = vector_of(lower, n),
                   U = vector_of(upper, n), W = vector_of(vmax, n);
        Vec lo(n), up(n);
        for (Eigen::Index i = 0; i < n; ++i) range_bounds(rate, Q[i], V[i], L[i], U[i], W[i], lo[i], up[i]);
        return py::make_tuple(lo, up);
      },
      py::arg("rate"), py::arg("q"), py::arg("v"), py::arg("lower"), py::arg("upper"),
      py::arg("vmax"),
      "wbc.JointRangeLimit's bounds (lo, up) on q'' per joint: the contact stack's formula");
  py::class_<TorqueLimitSpec>(m, "TorqueLimitSpec", "wbc.TorqueLimit: a bound per actuated row")
      .def(py::init([](Vec bound) { return TorqueLimitSpec{std::move(bound)}; }), py::kw_only(),
           py::arg("bound"))
      .def_readonly("bound", &TorqueLimitSpec::bound);
  py::class_<JointRangeLimitSpec>(m, "JointRangeLimitSpec",
                                  "wbc.JointRangeLimit: joints, ranges, velocity limits, rate")
      .def(py::init([](std::vector<int> qidx, std::vector<int> vidx, Vec lower, Vec upper,
                       Vec vmax, double rate) {
             return JointRangeLimitSpec{std::move(qidx), std::move(vidx), std::move(lower),
                                        std::move(upper), std::move(vmax), rate};
           }),
           py::kw_only(), py::arg("qidx"), py::arg("vidx"), py::arg("lower"), py::arg("upper"),
           py::arg("vmax"), py::arg("rate"))
      .def_readonly("rate", &JointRangeLimitSpec::rate);
  contact_solution_type = PyStructSequence_NewType(&contact_solution_desc);
  if (!contact_solution_type) throw py::error_already_set();
  m.add_object("ContactSolution", py::reinterpret_borrow<py::object>(
                                      reinterpret_cast<PyObject *>(contact_solution_type)));
  py::class_<ContactStack>(m, "ContactStack",
                           "The inverse-dynamics QP x = (q'', f): two ProxSuite dense QPs")
      .def(py::init<const ModelSpec &, std::vector<TaskSpec>, int, int, double,
                    std::vector<ContactSpec>, std::vector<int>, double, double,
                    const SolverSettings &, const SolverSettings &, const SolverSettings &,
                    const std::vector<ContactLimitSpec> &, double, const py::dict &,
                    const std::vector<std::string> &, const std::vector<std::string> &,
                    double>(),
           py::kw_only(), py::arg("model"), py::arg("tasks"), py::arg("n_eq"), py::arg("n_var"),
           py::arg("damping"), py::arg("contacts"), py::arg("unactuated"),
           py::arg("force_regularization"), py::arg("hard_weight"), py::arg("settings"),
           py::arg("retry_settings"), py::arg("relaxed_settings"), py::arg("limits"),
           py::arg("active_tolerance"),
           py::arg("statuses"), py::arg("limit_names"), py::arg("contact_names"),
           py::arg("pivot_ratio_min"))
      .def_readonly("n_params", &ContactStack::n_params)
      .def_readwrite("on_update", &ContactStack::on_update,
                     "None, or callable(q, v) at each update (the Python state of user rows)")
      .def_readonly("n_x", &ContactStack::n)
      .def_readonly("n_eq", &ContactStack::n_eqs)
      .def_readonly("n_in", &ContactStack::n_in)
      .def("set_levels", &ContactStack::set_levels, py::arg("rows"), py::arg("weights"),
           py::arg("damping"), py::arg("force_regularization"),
           "strict levels: each level's rows of the task rows and their weights")
      .def("solve_levels", &ContactStack::solve_levels,
           "the levels at the state of the last solve (wbc/backends/contact_strict.py)")
      .def_readonly("level_residuals", &ContactStack::lv_residual)
      .def_readonly("level_iterations", &ContactStack::lv_iterations)
      .def_readonly("level_met", &ContactStack::lv_met)
      .def_readwrite("direct_only", &ContactStack::direct_only,
                     "stage 0 alone: where it has no answer, status LEAST_SQUARES and x NaN")
      .def(
          "solve",
          [](ContactStack &s, const InArray &q, const InArray &v, const py::handle &params) {
            thread_local std::vector<double> buf;
            read_parameters(params, buf, s.n_params);
            s.update(vector_of(q, s.core.model.nq), vector_of(v, s.nv));
            return s.solve_current(buf.data());
          },
          py::arg("q"), py::arg("v"), py::arg("params"),
          "update at (q, v), solve: a ContactSolution")
      .def(
          "update",
          [](ContactStack &s, const InArray &q, const InArray &v) {
            s.update(vector_of(q, s.core.model.nq), vector_of(v, s.nv));
            return feedback_tuple(s.core);
          },
          py::arg("q"), py::arg("v"), "update at (q, v): (com, com velocity, momentum h_G)")
      .def(
          "solve_current",
          [](ContactStack &s, const py::handle &params) {
            if (s.q_now.size() == 0) throw std::invalid_argument("update(q, v) first");
            thread_local std::vector<double> buf;
            read_parameters(params, buf, s.n_params);
            return s.solve_current(buf.data());
          },
          py::arg("params"), "solve at the state of the last update")
      .def(
          "contact_position",
          [](const ContactStack &s, int k) {
            if (k < 0 || k >= int(s.contacts.size())) throw std::invalid_argument("contact index");
            py::list out;
            for (int r : s.contacts[size_t(k)].motion_rows)
              if (r < 3) out.append(s.c_pos[size_t(k)][r]);
            return py::tuple(out);
          },
          py::arg("k"), "contact k's coordinates along its linear motion rows at the last update [m]")
      .def("problem", [](const ContactStack &s) {
        py::dict out;  // wbc.formulation.QPProblem's fields, the first stage's
        out["H"] = Mat(s.H);
        out["g"] = Vec(s.g);
        out["A"] = Mat(s.A);
        out["b"] = Vec(s.b);
        if (s.n_in > 0) {
          out["C"] = Mat(s.C);
          out["l"] = Vec(s.l);
          out["u"] = Vec(s.u);
        }
        return out;
      });
}

}  // namespace
