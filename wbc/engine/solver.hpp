// The solver's side of the seam (wbc/solver.py): SolverSettings, SolveStatus and the
// wbc.solver.SolveStatus members, ProxSuite's status names, configure_qp (its proxsuite_qp),
// and the answers' structseq types, Solution (Stack) and ContactSolution (ContactStack).
#pragma once

#include <proxsuite/proxqp/dense/dense.hpp>

#include "common.hpp"

#include <string>

namespace {

// wbc.solver.SolverSettings: defined once in Python, handed over here.
struct SolverSettings {
  double eps_abs = 1e-11;
  int max_iter = 1000;
  double rho = 1e-9;
  double mu_eq = 1e-8;
  double hard_residual_factor = 1e3;
  double eps_dual_inf = 1e-8;
  double mu_in = 1e-4;
  double eps_primal_inf = 1e-4;
  double eps_rel = 0.0;
};

enum class SolveStatus { SOLVED = 0, LEAST_SQUARES = 1, NOT_CONVERGED = 2, INFEASIBLE = 3 };

const char *status_name(int s) {
  switch (pqp::QPSolverOutput(s)) {
    case pqp::QPSolverOutput::PROXQP_SOLVED:
      return "PROXQP_SOLVED";
    case pqp::QPSolverOutput::PROXQP_MAX_ITER_REACHED:
      return "PROXQP_MAX_ITER_REACHED";
    case pqp::QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE:
      return "PROXQP_PRIMAL_INFEASIBLE";
    case pqp::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE:
      return "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE";
    case pqp::QPSolverOutput::PROXQP_DUAL_INFEASIBLE:
      return "PROXQP_DUAL_INFEASIBLE";
    case pqp::QPSolverOutput::PROXQP_NOT_RUN:
      return "PROXQP_NOT_RUN";
  }
  return "PROXQP_UNKNOWN";
}

// ProxSuite's status name as a new reference to a Python str (made once per status and kept
// for the process: no Python object is released after the interpreter's end)
// the solver status of an answer found by the contact stack's stage 0 (one KKT solve)
PyObject *kkt_status() {
  static PyObject *name = PyUnicode_InternFromString("KKT");
  Py_INCREF(name);
  return name;
}

PyObject *face_status() {  // a wide QP answered on the last tick's face (contact_stages.hpp)
  static PyObject *name = PyUnicode_InternFromString("FACE");
  Py_INCREF(name);
  return name;
}

PyObject *status_str(int s) {
  static PyObject *cache[8] = {};
  const int k = (s >= 0 && s < 7) ? s : 7;
  if (!cache[k]) {
    cache[k] = PyUnicode_FromString(status_name(s));
    if (!cache[k]) throw py::error_already_set();
  }
  Py_INCREF(cache[k]);
  return cache[k];
}

// One solve's answer, for Python: a structseq type (named, read-only fields, as os.stat_result),
// made once at import. Its arrays are new numpy arrays (the caller keeps them past the next
// solve), status is the wbc.solver.SolveStatus member of the stack's statuses, solver_status
// ProxSuite's own status name.
PyStructSequence_Field solution_fields[] = {
    {"x", "the decision variables: q'' [rad/s^2]"},
    {"tau", "Eq. 18 torques M q'' + h [N m] (zeros unless solved)"},
    {"residual", "the stacked task residual A q'' - b, layout order"},
    {"status", "a wbc.solver.SolveStatus member"},
    {"solver_status", "ProxSuite's status name"},
    {"iterations", "ProxSuite iterations"},
    {"solve_us", "wall time of update + solve [us]"},
    {nullptr, nullptr}};
PyStructSequence_Desc solution_desc = {"wbc._core.Solution", "One solve of a compiled stack",
                                       solution_fields, 7};
PyTypeObject *solution_type = nullptr;

// the wbc.solver.SolveStatus members, by name, in SolveStatus's order
void read_statuses(const py::dict &members, py::object (&out)[4]) {
  const char *names[4] = {"SOLVED", "LEAST_SQUARES", "NOT_CONVERGED", "INFEASIBLE"};
  for (int k = 0; k < 4; ++k) {
    if (!members.contains(names[k]))
      throw std::invalid_argument(std::string("statuses: no ") + names[k]);
    out[k] = members[names[k]];
  }
}

// wbc.solver.proxsuite_qp: a QP with the settings' rho, mu_eq and mu_in, or the least-squares
// fallback (primal infeasibility solving) with ProxSuite's defaults
void configure_qp(pqp::dense::QP<double> &p, const SolverSettings &s, bool fallback,
                  bool tuned = true) {
  p.settings.eps_abs = s.eps_abs;
  p.settings.eps_rel = s.eps_rel;
  p.settings.max_iter = s.max_iter;
  p.settings.verbose = false;
  p.settings.eps_dual_inf = s.eps_dual_inf;
  p.settings.eps_primal_inf = s.eps_primal_inf;
  p.settings.primal_infeasibility_solving = fallback;
  if (tuned && !fallback) {
    p.settings.default_rho = s.rho;
    p.settings.default_mu_eq = s.mu_eq;
    p.settings.default_mu_in = s.mu_in;
  }
}

PyStructSequence_Field contact_solution_fields[] = {
    {"x", "the decision variables (q'', f)"},
    {"tau", "joint torques S (M q'' + h - J_f^T f) [N m], zeros on the unactuated rows"},
    {"residual", "the stacked task residual A q'' - b, layout order"},
    {"status", "a wbc.solver.SolveStatus member"},
    {"solver_status", "ProxSuite's status name (of the stage that answered)"},
    {"iterations", "ProxSuite iterations (of the stage that answered)"},
    {"solve_us", "wall time of both stages' update + solve [us]"},
    {"active", "per limit, its rows at a bound (a tuple of ints)"},
    {"limit_violation", "the largest amount a limit row leaves its bounds by"},
    {"dynamics_residual", "|M q'' + h - S^T tau - J_f^T f|_inf"},
    {"qdd", "q'' (a copy of x's head)"},
    {"forces", "contact name -> its force (f_x, f_z[, m_y]), copies of x's rows"},
    {"active_limits", "limit name -> its rows at a bound"},
    {"toe_torque", "the first moment contact's m_y (0 without one)"},
    {"com", "the COM at the state solved at, world (x, y, z) [m]"},
    {"com_velocity", "its velocity [m/s]"},
    {nullptr, nullptr}};
PyStructSequence_Desc contact_solution_desc = {
    "wbc._core.ContactSolution", "One solve of a compiled contact stack", contact_solution_fields,
    16};
PyTypeObject *contact_solution_type = nullptr;

}  // namespace
