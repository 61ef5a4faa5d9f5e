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
// The task stack mirrors the Python backend exactly (wbc/formulation.py's layout and assembly,
// wbc/solver.py's warm start, least-squares fallback and hard-residual check, Eq. 18 torques).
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
// mirroring wbc/backends/contact_python.py. Its answer is a ContactSolution.
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <proxsuite/proxqp/dense/dense.hpp>

#include "_faces.hpp"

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

namespace pinocchio {
// The joints a model description can name, those Pinocchio's URDF parser makes and a root:
// R{X,Y,Z}, P{X,Y,Z}, the unaligned revolute and prismatic, the unbounded (continuous)
// revolute RUB{X,Y,Z}, the free-flyer (a humanoid's base: talos, g1, solo12), and a composite
// of the 1-DoF ones (the jumper's planar base). Mimic is in the variant only because
// Pinocchio's algorithms query it by type.
template <typename _Scalar, int _Options>
struct JumperJointCollectionTpl {
  typedef _Scalar Scalar;
  static constexpr int Options = _Options;
  typedef JointModelRevoluteTpl<Scalar, Options, 0> JointModelRX;
  typedef JointModelRevoluteTpl<Scalar, Options, 1> JointModelRY;
  typedef JointModelRevoluteTpl<Scalar, Options, 2> JointModelRZ;
  typedef JointModelPrismaticTpl<Scalar, Options, 0> JointModelPX;
  typedef JointModelPrismaticTpl<Scalar, Options, 1> JointModelPY;
  typedef JointModelPrismaticTpl<Scalar, Options, 2> JointModelPZ;
  typedef JointModelRevoluteUnalignedTpl<Scalar, Options> JointModelRevoluteUnaligned;
  typedef JointModelPrismaticUnalignedTpl<Scalar, Options> JointModelPrismaticUnaligned;
  typedef JointModelRevoluteUnboundedTpl<Scalar, Options, 0> JointModelRUBX;
  typedef JointModelRevoluteUnboundedTpl<Scalar, Options, 1> JointModelRUBY;
  typedef JointModelRevoluteUnboundedTpl<Scalar, Options, 2> JointModelRUBZ;
  typedef JointModelFreeFlyerTpl<Scalar, Options> JointModelFreeFlyer;
  typedef JointModelCompositeTpl<Scalar, Options, JumperJointCollectionTpl> JointModelComposite;
  typedef JointModelMimicTpl<Scalar, Options, JumperJointCollectionTpl> JointModelMimic;
  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelPX, JointModelPY,
                         JointModelPZ, JointModelRevoluteUnaligned, JointModelPrismaticUnaligned,
                         JointModelRUBX, JointModelRUBY, JointModelRUBZ, JointModelFreeFlyer,
                         boost::recursive_wrapper<JointModelComposite>,
                         boost::recursive_wrapper<JointModelMimic>>
      JointModelVariant;
  typedef JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
  typedef JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
  typedef JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
  typedef JointDataPrismaticTpl<Scalar, Options, 0> JointDataPX;
  typedef JointDataPrismaticTpl<Scalar, Options, 1> JointDataPY;
  typedef JointDataPrismaticTpl<Scalar, Options, 2> JointDataPZ;
  typedef JointDataRevoluteUnalignedTpl<Scalar, Options> JointDataRevoluteUnaligned;
  typedef JointDataPrismaticUnalignedTpl<Scalar, Options> JointDataPrismaticUnaligned;
  typedef JointDataRevoluteUnboundedTpl<Scalar, Options, 0> JointDataRUBX;
  typedef JointDataRevoluteUnboundedTpl<Scalar, Options, 1> JointDataRUBY;
  typedef JointDataRevoluteUnboundedTpl<Scalar, Options, 2> JointDataRUBZ;
  typedef JointDataFreeFlyerTpl<Scalar, Options> JointDataFreeFlyer;
  typedef JointDataCompositeTpl<Scalar, Options, JumperJointCollectionTpl> JointDataComposite;
  typedef JointDataMimicTpl<Scalar, Options, JumperJointCollectionTpl> JointDataMimic;
  typedef boost::variant<JointDataRX, JointDataRY, JointDataRZ, JointDataPX, JointDataPY,
                         JointDataPZ, JointDataRevoluteUnaligned, JointDataPrismaticUnaligned,
                         JointDataRUBX, JointDataRUBY, JointDataRUBZ, JointDataFreeFlyer,
                         boost::recursive_wrapper<JointDataComposite>,
                         boost::recursive_wrapper<JointDataMimic>>
      JointDataVariant;
};
}  // namespace pinocchio

namespace {

namespace py = pybind11;
namespace pqp = proxsuite::proxqp;
using faces::nnls;
using faces::solve_split;
using faces::split;
using faces::Split;

using JC = pinocchio::JumperJointCollectionTpl<double, 0>;
using Model = pinocchio::ModelTpl<double, 0, pinocchio::JumperJointCollectionTpl>;
using Data = pinocchio::DataTpl<double, 0, pinocchio::JumperJointCollectionTpl>;
using JointModel = pinocchio::JointModelTpl<double, 0, pinocchio::JumperJointCollectionTpl>;
using SE3 = pinocchio::SE3Tpl<double, 0>;
using Inertia = pinocchio::InertiaTpl<double, 0>;
using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using QPMat = pqp::dense::Mat<double>;
using CRef = Eigen::Ref<const Vec>;

// Raised on a wrong shape or a non-finite entry; Python turns it into wbc.InvalidInput.
struct BadState : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

SE3 se3_from(const Eigen::Matrix4d &T) {
  return SE3(Eigen::Matrix3d(T.topLeftCorner<3, 3>()), Eigen::Vector3d(T.topRightCorner<3, 1>()));
}

// a 1-DoF joint by its Pinocchio short name (axis: of an unaligned one)
template <typename F>
void with_simple_joint(const std::string &type, const Eigen::Vector3d &axis, F &&f) {
  if (type == "JointModelRevoluteUnaligned") return f(JC::JointModelRevoluteUnaligned(axis));
  if (type == "JointModelPrismaticUnaligned") return f(JC::JointModelPrismaticUnaligned(axis));
  if (type == "JointModelRUBX") return f(JC::JointModelRUBX());
  if (type == "JointModelRUBY") return f(JC::JointModelRUBY());
  if (type == "JointModelRUBZ") return f(JC::JointModelRUBZ());
  if (type == "JointModelRX") return f(JC::JointModelRX());
  if (type == "JointModelRY") return f(JC::JointModelRY());
  if (type == "JointModelRZ") return f(JC::JointModelRZ());
  if (type == "JointModelPX") return f(JC::JointModelPX());
  if (type == "JointModelPY") return f(JC::JointModelPY());
  if (type == "JointModelPZ") return f(JC::JointModelPZ());
  throw std::invalid_argument("unsupported joint type " + type);
}

bool constant_subspace(const std::string &type) { return type != "JointModelComposite"; }

// The model description of wbc/_compiled.py's export_model: one JointSpec per joint.
struct SubJointSpec {
  std::string type;
  Eigen::Matrix4d placement = Eigen::Matrix4d::Identity();
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // an unaligned joint's
};

struct JointSpec {
  int parent = 0;
  std::string type;
  Eigen::Matrix4d placement = Eigen::Matrix4d::Identity();
  double mass = 0.0;
  Eigen::Vector3d lever = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();
  std::string name;
  std::vector<SubJointSpec> subjoints;  // the joints of a composite, in order
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // an unaligned joint's
};

struct ModelSpec {
  std::vector<JointSpec> joints;
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();
  Vec armature;
};

Model build_model(const ModelSpec &spec, bool &drift_from_dag) {
  Model model;
  drift_from_dag = true;
  for (const auto &j : spec.joints) {
    if (j.parent < 0 || j.parent >= int(model.njoints))
      throw std::invalid_argument("joint " + j.name + ": parent out of range");
    pinocchio::JointIndex id = 0;
    const SE3 placement = se3_from(j.placement);
    if (j.type == "JointModelComposite") {
      JC::JointModelComposite composite;
      for (const auto &sub : j.subjoints)
        with_simple_joint(sub.type, sub.axis, [&](const auto &jm) {
          composite.addJoint(jm, se3_from(sub.placement));
        });
      if (composite.joints.empty())
        throw std::invalid_argument("joint " + j.name + ": empty composite");
      id = model.addJoint(pinocchio::JointIndex(j.parent), JointModel(composite), placement,
                          j.name);
    } else if (j.type == "JointModelFreeFlyer") {
      id = model.addJoint(pinocchio::JointIndex(j.parent), JointModel(JC::JointModelFreeFlyer()),
                          placement, j.name);
    } else {
      with_simple_joint(j.type, j.axis, [&](const auto &jm) {
        id = model.addJoint(pinocchio::JointIndex(j.parent), JointModel(jm), placement, j.name);
      });
    }
    drift_from_dag = drift_from_dag && constant_subspace(j.type);
    model.inertias[id] = Inertia(j.mass, j.lever, j.inertia);
  }
  model.gravity.linear(spec.gravity);
  if (spec.armature.size() != model.nv) throw std::invalid_argument("armature: size nv expected");
  model.armature = spec.armature;
  return model;
}

double total_mass(const Model &model) {
  double m = 0.0;
  for (pinocchio::JointIndex i = 1; i < pinocchio::JointIndex(model.njoints); ++i)
    m += model.inertias[i].mass();
  return m;
}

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

// -- the task stack ------------------------------------------------------------------------
// The kinds of task whose rows are computed here; any task whose rows are constant (couplings)
// is CONSTANT, its rows given once by Python; any other task (a user's wbc.Task subclass) is
// PYTHON: its rows come from its callable at each tick, inside this stack (the extension point).
enum class TaskKind { COM = 0, ZMP = 1, POSTURE = 2, CONSTANT = 3, PYTHON = 4 };

// The per-tick parameters of a kind, in the order assemble() reads them. A name with
// per_row = true stands for `dim` values (one per row of the task).
struct Parameter {
  std::string name;
  bool per_row = false;
};

std::vector<Parameter> parameter_names(TaskKind kind) {
  switch (kind) {
    case TaskKind::COM:
      return {{"acceleration"}, {"position"}, {"velocity"}, {"kp"}, {"kd"}};
    case TaskKind::ZMP:
      return {{"point"}, {"ground_height"}};
    case TaskKind::POSTURE:
      return {{"kp"}, {"kd"}, {"reference_values", true}};
    case TaskKind::CONSTANT:
    case TaskKind::PYTHON:
      return {};
  }
  return {};
}

int parameter_count(TaskKind kind, int dim) {
  int n = 0;
  for (const auto &p : parameter_names(kind)) n += p.per_row ? dim : 1;
  return n;
}

// One task of the stack, in the order of wbc/formulation.py's layout (hard, soft with a varying
// matrix, soft with a constant one).
struct TaskSpec {
  TaskKind kind = TaskKind::CONSTANT;
  int dim = 0;
  double weight = 1.0;
  bool constant_matrix = false, constant = false;
  int axis = 0;                 // COM: 0, 1, 2; ZMP: 0 (x) or 1 (y)
  std::vector<int> qidx, vidx;  // POSTURE: the joints' indices in q and v
  std::optional<Mat> A;         // the rows' matrix where it is constant
  std::optional<Vec> b;         // and their right-hand side where the task is constant
  py::object fn = py::none();   // PYTHON: callable() -> (A, b) at the stack's current state
  // filled by the stack
  int row = 0;    // first row in the stacked rows
  int param = 0;  // first parameter in the per-tick parameter vector
};

// A limit's rows l <= C x <= u: constant (wbc.limits.Limit with constant = True), or, with fn,
// those of a limit whose rows vary (a user's wbc.Limit): fn() -> (C, l, u) at each tick, of the
// shape of the rows given at construction.
struct LimitSpec {
  Mat C;
  Vec l, u;
  py::object fn = py::none();
};

// a Python task's or limit's array (a callable's answer), converted: a real array of the shape
// expected (the Python face checks and names a bad one before it comes here)
using RowArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using RowMap = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>;

RowArray row_array(const py::handle &h, Eigen::Index rows, Eigen::Index cols, const char *what) {
  auto a = py::cast<RowArray>(h);
  const bool ok = cols < 0 ? (a.ndim() == 1 && a.shape(0) == rows)
                           : (a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols);
  if (!ok)
    throw std::invalid_argument(std::string(what) + ": an array of shape (" +
                                std::to_string(rows) + (cols < 0 ? "" : ", " + std::to_string(cols)) +
                                ") expected");
  return a;
}

// a callable's rows: a tuple of `parts` arrays
py::tuple call_rows(const py::object &fn, size_t parts, const char *what) {
  py::object out = fn();
  if (!py::isinstance<py::tuple>(out) || py::len(out) != parts)
    throw std::invalid_argument(std::string(what) + ": a tuple of " + std::to_string(parts) +
                                " arrays expected");
  return py::reinterpret_borrow<py::tuple>(out);
}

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
};

enum class SolveStatus { SOLVED = 0, LEAST_SQUARES = 1, NOT_CONVERGED = 2, INFEASIBLE = 3 };

const char *status_name(int s);

// ProxSuite's status name as a new reference to a Python str (made once per status and kept
// for the process: no Python object is released after the interpreter's end)
// the solver status of an answer found by the contact stack's stage 0 (one KKT solve)
PyObject *kkt_status() {
  static PyObject *name = PyUnicode_InternFromString("KKT");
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

py::array_t<double> to_array(const Vec &v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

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
  p.settings.eps_rel = 0.0;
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

// The task rows of a stack, in wbc/formulation.py's layout (StackAssembly): the rows and their
// weights, and the Hessian and gradient they give over q''. Stack and ContactStack share it.
struct TaskBlock {
  int nv, n_eq, n_var, n_rows, n_params;
  std::vector<TaskSpec> tasks;
  RowMat rows_A;
  Vec rows_b, weights, neg_weights_soft;
  QPMat H_fixed, H;
  Vec g;
  bool g_varies = false, assembled_once = false;
  Vec w_var, wb;  // assemble's weights of the varying soft rows and its scratch (sized once)
  RowMat WS;      // assemble's scratch: those rows times their weights

  // n_eq: rows of the hard tasks; n_var: n_eq + the rows of the soft tasks whose matrix varies
  // (wbc.formulation.StackLayout)
  TaskBlock(const Model &model, std::vector<TaskSpec> task_list, int n_eq_, int n_var_,
            double damping)
      : nv(model.nv), n_eq(n_eq_), n_var(n_var_), n_rows(0), n_params(0),
        tasks(std::move(task_list)) {
    std::vector<double> w;
    for (auto &s : tasks) {
      s.row = n_rows;
      s.param = n_params;
      switch (s.kind) {
        case TaskKind::COM:
        case TaskKind::ZMP:
          if (s.dim != 1) throw std::invalid_argument("COM and ZMP tasks have one row");
          if (s.axis < 0 || s.axis > (s.kind == TaskKind::COM ? 2 : 1))
            throw std::invalid_argument("task axis out of range");
          break;
        case TaskKind::POSTURE:
          if (int(s.qidx.size()) != s.dim || int(s.vidx.size()) != s.dim)
            throw std::invalid_argument("posture task: one q and v index per row");
          for (int k = 0; k < s.dim; ++k)
            if (s.qidx[k] < 0 || s.qidx[k] >= model.nq || s.vidx[k] < 0 || s.vidx[k] >= nv)
              throw std::invalid_argument("posture task: joint index out of range");
          break;
        case TaskKind::CONSTANT:
          if (!s.constant || !s.A || !s.b)
            throw std::invalid_argument("constant task: rows A and b expected");
          break;
        case TaskKind::PYTHON:
          if (s.constant || s.fn.is_none() || !PyCallable_Check(s.fn.ptr()))
            throw std::invalid_argument("Python task: a callable fn expected (not constant)");
          break;
      }
      if ((s.constant_matrix || s.constant) && !s.A)
        throw std::invalid_argument("task with a constant matrix: rows A expected");
      n_params += parameter_count(s.kind, s.dim);
      for (int k = 0; k < s.dim; ++k) w.push_back(s.weight);
      n_rows += s.dim;
    }
    if (n_eq < 0 || n_var < n_eq || n_var > n_rows) throw std::invalid_argument("layout");
    rows_A = RowMat::Zero(n_rows, nv);
    rows_b = Vec::Zero(n_rows);
    weights = Eigen::Map<Vec>(w.data(), Eigen::Index(w.size()));
    for (const auto &s : tasks) {
      if (s.A) {
        if (s.A->cols() != nv || s.A->rows() != s.dim) throw std::invalid_argument("task rows A");
        rows_A.middleRows(s.row, s.dim) = *s.A;
      }
      if (s.b) {
        if (s.b->size() != s.dim) throw std::invalid_argument("task rows b");
        rows_b.segment(s.row, s.dim) = *s.b;
      }
    }
    neg_weights_soft = -weights.tail(n_rows - n_eq);
    w_var = weights.segment(n_eq, n_var - n_eq);
    wb = Vec::Zero(n_rows - n_eq);
    WS = RowMat::Zero(n_var - n_eq, nv);
    for (const auto &s : tasks)
      if (s.row >= n_eq && !s.constant) g_varies = true;
    // H_fixed: damping on the diagonal plus the soft rows whose matrix is constant
    H_fixed = QPMat::Zero(nv, nv);
    if (damping > 0.0) H_fixed.diagonal().setConstant(damping);
    const auto Af = rows_A.bottomRows(n_rows - n_var);
    const Vec wf = weights.tail(n_rows - n_var);
    H_fixed.noalias() += Af.transpose() * (wf.asDiagonal() * Af);
    H = H_fixed;
    g = Vec::Zero(nv);
  }

  // fill the varying rows from the state (core at q, v) and the task parameters p; returns
  // (H changed, g changed)
  std::pair<bool, bool> assemble(const Core &core, const Vec &q, const Vec &v, const double *p) {
    const Data &d = core.data;
    const auto &c = d.com[0];
    const auto &vc = d.vcom[0];
    const Vec &drift = core.drift;
    for (const auto &s : tasks) {
      if (s.constant) continue;
      const double *tp = p + s.param;
      switch (s.kind) {
        case TaskKind::COM: {
          const int i = s.axis;
          const double des = tp[0] + tp[3] * (tp[1] - c[i]) + tp[4] * (tp[2] - vc[i]);
          if (!s.constant_matrix) rows_A.row(s.row) = d.Jcom.row(i);
          rows_b[s.row] = des - core.com_drift[i];
          break;
        }
        case TaskKind::ZMP: {
          const double point = tp[0], height = tp[1];
          const double sc = 1.0 / (core.mass * core.gravity);
          const double zc = c[2] - height;
          double w[6];
          double off;
          if (s.axis == 0) {
            off = c[0] - point;
            w[0] = -zc * sc, w[1] = 0.0, w[2] = off * sc, w[3] = 0.0, w[4] = -sc, w[5] = 0.0;
          } else {
            off = c[1] - point;
            w[0] = 0.0, w[1] = -zc * sc, w[2] = off * sc, w[3] = sc, w[4] = 0.0, w[5] = 0.0;
          }
          const double wd =
              w[0] * drift[0] + w[1] * drift[1] + w[2] * drift[2] + w[3] * drift[3] + w[4] * drift[4];
          if (!s.constant_matrix) {
            auto row = rows_A.row(s.row);
            for (int j = 0; j < nv; ++j) {
              double acc = 0.0;
              for (int k = 0; k < 6; ++k) acc += w[k] * d.Ag(k, j);
              row[j] = acc;
            }
          }
          rows_b[s.row] = -off - wd;
          break;
        }
        case TaskKind::POSTURE: {
          const double kp = tp[0], kd = tp[1];
          for (int k = 0; k < s.dim; ++k)
            rows_b[s.row + k] = kp * (tp[2 + k] - q[s.qidx[k]]) - kd * v[s.vidx[k]];
          break;
        }
        case TaskKind::PYTHON: {
          const py::tuple t = call_rows(s.fn, 2, "task rows");
          if (!s.constant_matrix) {
            const auto Aa = row_array(t[0], s.dim, nv, "task rows A");
            rows_A.middleRows(s.row, s.dim) = RowMap(Aa.data(), s.dim, nv);
          }
          const auto ba = row_array(t[1], s.dim, -1, "task rows b");
          rows_b.segment(s.row, s.dim) = Eigen::Map<const Vec>(ba.data(), s.dim);
          break;
        }
        default:
          break;
      }
    }
    const bool h_changed = n_var > n_eq;
    if (h_changed) {
      const auto S = rows_A.middleRows(n_eq, n_var - n_eq);
      WS.noalias() = w_var.asDiagonal() * S;  // (no temporary per tick)
      H = H_fixed;
      H.noalias() += S.transpose() * WS;
    }
    if (g_varies || !assembled_once) {
      wb = neg_weights_soft.cwiseProduct(rows_b.tail(n_rows - n_eq));
      g.noalias() = rows_A.bottomRows(n_rows - n_eq).transpose() * wb;
    }
    assembled_once = true;
    return {h_changed, g_varies};
  }
};

struct Stack {
  Core core;
  TaskBlock tb;
  int nv, n_eq, n_in;
  QPMat C_in;  // the limits' rows, stacked (constant, but those of the varying limits)
  Vec l_in, u_in;
  struct VaryingLimit {
    int row, k;
    py::object fn;
  };
  std::vector<VaryingLimit> varying;  // the limits whose rows come from Python at each tick
  py::object on_update = py::none();  // callable(q, v) at each update: the Python state's
  QPMat A_eq;  // the hard rows, as ProxSuite takes them (column-major)
  Vec b_eq;
  SolverSettings settings;
  py::object statuses[4];  // the wbc.solver.SolveStatus members, in SolveStatus's order
  Vec x, tau, r;           // the last solve's answer
  pqp::dense::QP<double> qp, qp_ls;
  bool qp_ready = false, qp_ls_ready = false;

  Stack(const ModelSpec &model, std::vector<TaskSpec> task_list, int n_eq_, int n_var_,
        double damping, const SolverSettings &settings_, const std::vector<LimitSpec> &limits,
        const py::dict &status_members)
      : core(model), tb(core.model, std::move(task_list), n_eq_, n_var_, damping),
        nv(core.model.nv), n_eq(n_eq_), n_in(stacked_rows(limits)), settings(settings_),
        qp(nv, n_eq_, n_in), qp_ls(nv, n_eq_, n_in) {
    read_statuses(status_members, statuses);
    C_in = QPMat::Zero(n_in, nv);
    l_in = Vec::Zero(n_in);
    u_in = Vec::Zero(n_in);
    int r = 0;
    for (const auto &lim : limits) {
      const auto k = lim.C.rows();
      if (lim.C.cols() != nv || lim.l.size() != k || lim.u.size() != k)
        throw std::invalid_argument("limit rows: C (k, nv), l and u (k,) expected");
      C_in.middleRows(r, k) = lim.C;
      l_in.segment(r, k) = lim.l;
      u_in.segment(r, k) = lim.u;
      if (!lim.fn.is_none()) varying.push_back({r, int(k), lim.fn});
      r += int(k);
    }
    A_eq = QPMat::Zero(n_eq, nv);
    b_eq = Vec::Zero(n_eq);
    configure();
  }

  // wbc.solver.proxsuite_qp: the main QP with the settings' rho and mu_eq, the fallback
  // (primal infeasibility solving) with ProxSuite's defaults
  void configure() {
    configure_qp(qp, settings, false);
    configure_qp(qp_ls, settings, true);
  }

  // after a failed solve: new ProxSuite objects, built (cold) at the next solve, so that a
  // failed answer is never the next one's warm start (wbc.solver.ProxQPSolver.reset)
  void reset() {
    qp_ls = pqp::dense::QP<double>(nv, n_eq, n_in);
    qp_ls_ready = false;
    reset_main();
  }

  // the main QP alone, when the fallback answered (wbc.solver.ProxQPSolver.solve)
  void reset_main() {
    qp = pqp::dense::QP<double>(nv, n_eq, n_in);
    qp_ready = false;
    configure();
  }

  pqp::dense::QP<double> &solve_with(bool ls, bool h_changed, bool g_changed) {
    auto &p = ls ? qp_ls : qp;
    bool &ready = ls ? qp_ls_ready : qp_ready;
    A_eq = tb.rows_A.topRows(n_eq);
    b_eq = tb.rows_b.head(n_eq);
    const QPMat &A = A_eq, &H = tb.H;
    const Vec &b = b_eq, &g = tb.g;
    if (!ready) {
      if (n_in > 0)
        p.init(H, g, A, b, C_in, l_in, u_in);
      else
        p.init(H, g, A, b, proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt);
      p.solve();
      // warm start only once a previous result exists (ProxSuite 0.8 crashes otherwise)
      p.settings.initial_guess = pqp::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
      ready = true;
      return p;
    }
    using OM = proxsuite::optional<Eigen::Ref<const QPMat>>;
    using OV = proxsuite::optional<Eigen::Ref<const Vec>>;
    // constant limits: ProxSuite keeps C, l, u from init
    const bool vary = !varying.empty();
    p.update(h_changed ? OM(H) : OM(proxsuite::nullopt), g_changed ? OV(g) : OV(proxsuite::nullopt),
             A, b, vary ? OM(C_in) : OM(proxsuite::nullopt), vary ? OV(l_in) : OV(proxsuite::nullopt),
             vary ? OV(u_in) : OV(proxsuite::nullopt));
    p.solve();
    return p;
  }

  Vec q_now, v_now;

  void update(const CRef &q, const CRef &v) {
    core.update(q, v);
    q_now = q;
    v_now = v;
    if (!on_update.is_none()) on_update(to_array(q_now), to_array(v_now));
  }

  // status as wbc.solver: SOLVED, else LEAST_SQUARES (the fallback answered, or the hard rows
  // are not met to the tolerance), NOT_CONVERGED (iteration limit), INFEASIBLE
  py::object solve_current(const double *params) {
    auto [h_changed, g_changed] = tb.assemble(core, q_now, v_now, params);
    for (const auto &lim : varying) write_limit_rows(lim.fn, lim.row, lim.k, nv, C_in, l_in, u_in);
    const auto start = std::chrono::steady_clock::now();
    auto *p = &solve_with(false, h_changed, g_changed);
    auto raw = p->results.info.status;
    SolveStatus status = SolveStatus::SOLVED;
    if (raw != pqp::QPSolverOutput::PROXQP_SOLVED) {
      // the main QP's own iterate failed: it must not warm-start the next solve
      reset_main();
      p = &solve_with(true, true, true);
      raw = p->results.info.status;
      status = SolveStatus::LEAST_SQUARES;
    }
    const double solve_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start)
            .count();
    x = p->results.x;
    r.noalias() = tb.rows_A * x;
    r -= tb.rows_b;
    const int iterations = int(p->results.info.iter);
    if ((raw != pqp::QPSolverOutput::PROXQP_SOLVED &&
         raw != pqp::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE) ||
        !std::isfinite(x.dot(core.zero_v))) {
      status = raw == pqp::QPSolverOutput::PROXQP_MAX_ITER_REACHED ? SolveStatus::NOT_CONVERGED
                                                                   : SolveStatus::INFEASIBLE;
      tau.setZero(nv);
      reset();
    } else {
      if (status == SolveStatus::SOLVED && n_eq > 0) {
        const double hard_res = r.head(n_eq).cwiseAbs().maxCoeff();
        const double b_max = std::max(1.0, tb.rows_b.head(n_eq).cwiseAbs().maxCoeff());
        if (hard_res > settings.hard_residual_factor * settings.eps_abs * b_max)
          status = SolveStatus::LEAST_SQUARES;
      }
      tau.noalias() = core.data.M * x;
      tau += core.data.nle;
    }
    PyObject *out = PyStructSequence_New(solution_type);
    if (!out) throw py::error_already_set();
    // SetItem steals the references
    PyStructSequence_SetItem(out, 0, to_array(x).release().ptr());
    PyStructSequence_SetItem(out, 1, to_array(tau).release().ptr());
    PyStructSequence_SetItem(out, 2, to_array(r).release().ptr());
    PyStructSequence_SetItem(out, 3, statuses[int(status)].inc_ref().ptr());
    PyStructSequence_SetItem(out, 4, status_str(int(raw)));
    PyStructSequence_SetItem(out, 5, PyLong_FromLong(iterations));
    PyStructSequence_SetItem(out, 6, PyFloat_FromDouble(solve_us));
    return py::reinterpret_steal<py::object>(out);
  }
};

// -- helpers for Python --------------------------------------------------------------------
// q or v from Python: a list or any real array, converted; one-dimensional of size n (as
// RobotState.update demands: a (4, 1) array is refused too)
using InArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

Eigen::Map<const Vec> vector_of(const InArray &a, Eigen::Index n) {
  if (a.ndim() != 1 || a.shape(0) != n) throw BadState("shape");
  return Eigen::Map<const Vec>(a.data(), n);
}

// a Python list (or tuple) of floats into a buffer, without a numpy round trip
void read_params(const py::handle &seq, std::vector<double> &buf, int n) {
  PyObject *o = seq.ptr();
  PyObject *fast = PySequence_Fast(o, "parameters: a list of floats expected");
  if (!fast) throw py::error_already_set();
  const Py_ssize_t len = PySequence_Fast_GET_SIZE(fast);
  if (len != n) {
    Py_DECREF(fast);
    throw std::invalid_argument("parameters: " + std::to_string(n) + " values expected, got " +
                                std::to_string(len));
  }
  buf.resize(size_t(n));
  PyObject **items = PySequence_Fast_ITEMS(fast);
  for (Py_ssize_t i = 0; i < len; ++i) {
    const double value = PyFloat_AsDouble(items[i]);
    if (value == -1.0 && PyErr_Occurred()) {
      Py_DECREF(fast);
      throw py::error_already_set();
    }
    buf[size_t(i)] = value;
  }
  Py_DECREF(fast);
}

// -- per-tick parameters read where Python holds them -------------------------------------
// One task's or contact's per-tick parameters, read straight from the object: its float fields
// (instance attributes, each an exact finite float as the Python setters store them), then a
// dict's values by key (a posture's reference, by joint name), then a point that is None or a
// float64 array (a contact's reference: a flag and its coordinates). Where anything is not what
// that fast path expects (an int in the dict, a key missing, a tuple for the point, a NaN), the
// source's Python gather is called instead: it validates, converts and raises the project's
// errors (wbc/backends/compiled.py), so both paths give the same values or the same error.
struct ParameterSource {
  py::object obj;
  std::vector<py::object> fields;  // attribute names (interned strings)
  py::object mapping;              // attribute name of the dict, or None
  std::vector<py::object> keys;    // its keys, in order
  py::object point;                // attribute name of the point, or None
  int point_dim = 0;
  py::object gather;  // callable(obj) -> a sequence of `count` numbers: the checked path
  int count = 0;
};

struct ParameterReader {
  std::vector<ParameterSource> sources;
  int n = 0;
  long fallbacks = 0;    // reads that took a source's Python gather
  bool pending = false;  // the last read: a point was None while its source's fields were not 0

  explicit ParameterReader(std::vector<ParameterSource> list) : sources(std::move(list)) {
    for (auto &s : sources) {
      const int fast = int(s.fields.size()) + int(s.keys.size()) +
                       (s.point.is_none() ? 0 : 1 + s.point_dim);
      if (fast != s.count || s.point_dim < 0)
        throw std::invalid_argument("parameter source: count != fields + keys + point");
      for (auto &f : s.fields) f = intern(f);
      if (!s.mapping.is_none()) s.mapping = intern(s.mapping);
      if (!s.point.is_none()) s.point = intern(s.point);
      n += s.count;
    }
  }

  static py::object intern(const py::object &name) {
    if (!PyUnicode_Check(name.ptr())) throw std::invalid_argument("parameter source: names");
    PyObject *s = name.ptr();
    Py_INCREF(s);
    PyUnicode_InternInPlace(&s);
    return py::reinterpret_steal<py::object>(s);
  }

  // an exact finite float, or false (a new reference is released here)
  static bool finite_float(PyObject *value, double &out) {
    if (!value || !PyFloat_CheckExact(value)) return false;
    out = PyFloat_AS_DOUBLE(value);
    return std::isfinite(out);
  }

  static bool read_fast(const ParameterSource &s, double *out, bool &pending) {
    PyObject *o = s.obj.ptr();
    int k = 0;
    bool any_field = false;
    for (const auto &name : s.fields) {
      PyObject *value = PyObject_GetAttr(o, name.ptr());
      if (!value) {
        PyErr_Clear();
        return false;
      }
      const bool ok = finite_float(value, out[k]);
      Py_DECREF(value);
      if (!ok) return false;
      any_field = any_field || out[k] != 0.0;
      ++k;
    }
    if (!s.mapping.is_none()) {
      PyObject *d = PyObject_GetAttr(o, s.mapping.ptr());
      if (!d) {
        PyErr_Clear();
        return false;
      }
      bool ok = PyDict_CheckExact(d) && PyDict_GET_SIZE(d) == Py_ssize_t(s.keys.size());
      for (size_t i = 0; ok && i < s.keys.size(); ++i)
        ok = finite_float(PyDict_GetItem(d, s.keys[i].ptr()), out[k++]);  // borrowed
      Py_DECREF(d);
      if (!ok) return false;
    }
    if (!s.point.is_none()) {
      PyObject *p = PyObject_GetAttr(o, s.point.ptr());
      if (!p) {
        PyErr_Clear();
        return false;
      }
      auto point = py::reinterpret_steal<py::object>(p);
      if (point.is_none()) {
        out[k++] = 0.0;
        for (int i = 0; i < s.point_dim; ++i) out[k++] = 0.0;
        pending = pending || any_field;
      } else {
        using Exact = py::array_t<double, py::array::c_style>;
        if (!Exact::check_(point)) return false;
        const auto a = py::reinterpret_borrow<Exact>(point);
        if (a.ndim() != 1 || a.shape(0) != s.point_dim) return false;
        out[k++] = 1.0;
        for (int i = 0; i < s.point_dim; ++i)
          if (!std::isfinite(out[k++] = a.data()[i])) return false;
      }
    }
    return true;
  }

  void read_slow(const ParameterSource &s, double *out) {
    ++fallbacks;
    py::object values = s.gather(s.obj);
    std::vector<double> buf;
    read_params(values, buf, s.count);
    std::copy(buf.begin(), buf.end(), out);
    if (!s.point.is_none()) {  // the flag follows the fields
      const int flag = s.count - 1 - s.point_dim;
      bool any_field = false;
      for (int i = 0; i < flag; ++i) any_field = any_field || out[i] != 0.0;
      pending = pending || (out[flag] == 0.0 && any_field);
    }
  }

  void read(double *out) {
    pending = false;
    for (const auto &s : sources) {
      bool p = false;
      if (read_fast(s, out, p))
        pending = pending || p;
      else
        read_slow(s, out);
      out += s.count;
    }
  }
};

// a stack's parameters: a ParameterReader's, or a sequence of numbers (read_params)
void read_parameters(const py::handle &params, std::vector<double> &buf, int n) {
  if (py::isinstance<ParameterReader>(params)) {
    auto &reader = params.cast<ParameterReader &>();
    if (reader.n != n)
      throw std::invalid_argument("parameters: " + std::to_string(n) + " values expected, got " +
                                  std::to_string(reader.n));
    buf.resize(size_t(n));
    reader.read(buf.data());
  } else {
    read_params(params, buf, n);
  }
}

py::tuple feedback_tuple(const Core &c) {
  const auto &com = c.data.com[0], &vcom = c.data.vcom[0];
  const auto hg = c.data.hg.toVector();
  return py::make_tuple(py::make_tuple(com[0], com[1], com[2]),
                        py::make_tuple(vcom[0], vcom[1], vcom[2]),
                        py::make_tuple(hg[0], hg[1], hg[2], hg[3], hg[4], hg[5]));
}

// -- the inverse-dynamics QP x = (q'', f) -----------------------------------------------------
// wbc.ContactQPController on a floating model, one tick per call: the robot terms (Core), each
// contact's world-aligned Jacobian rows, drift, position and velocity, the task rows
// (TaskBlock), the dynamics' unactuated rows, the contact rows, the limits' rows, then two
// ProxSuite QPs built once and warm-started (wbc/backends/contact_python.py, operation for
// operation): the first with the hard tasks as equalities, the second (when the first fails)
// with them in the objective, weighted by hard_weight, at the relaxed settings.

// A point contact (wbc.PointContact) at a frame: its parent joint and its placement in that
// joint's frame (the model description has no frames), and whether it also gives a moment
// about +y. Its gains and reference are per-tick parameters (contact_parameter_names).
struct ContactSpec {
  int joint = 0;
  Eigen::Matrix4d placement = Eigen::Matrix4d::Identity();
  bool moment = false;
};

// the per-tick parameters of a contact, in the order the stack reads them (has_reference 0:
// the reference is where the contact is now, as ContactState sets it at its first update)
std::vector<std::string> contact_parameter_names() {
  return {"kp", "kd", "has_reference", "reference_x", "reference_z"};
}
constexpr int CONTACT_PARAMS = 5;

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

int force_dim(const std::vector<ContactSpec> &contacts) {
  int n = 0;
  for (const auto &c : contacts) n += c.moment ? 3 : 2;
  return n;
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

struct ContactStack {
  using J6Mat = Eigen::Matrix<double, 6, Eigen::Dynamic>;
  using QP = pqp::dense::QP<double>;
  struct TorqueRows {
    int row;
    Vec bound;
  };
  struct RangeRows {
    int row;
    JointRangeLimitSpec spec;
  };

  Core core;
  TaskBlock tb;
  std::vector<ContactSpec> contacts;
  std::vector<int> unactuated, actuated;
  // nf force variables, n = nv + nf; equalities: n_task hard task rows, n_u dynamics rows,
  // n_c contact rows (n_phys = n_u + n_c: the second stage's), n_in limit rows
  int nv, nf, n, n_task, n_u, n_c, n_phys, n_eqs, n_in, n_params;
  double force_reg, hard_weight, active_tol;
  SolverSettings settings, retry_settings, relaxed_settings;
  // each stage with the settings, then (where that fails) with ProxSuite's defaults
  QP qp, qp2, qp_r, qp_r2;
  bool qp_ready = false, qp2_ready = false, qp_r_ready = false, qp_r2_ready = false;
  bool assembled_once = false;
  py::object statuses[4];
  std::vector<SE3> placements;
  std::vector<J6Mat> J6;    // each contact's LOCAL_WORLD_ALIGNED Jacobian
  Mat Jf;                   // (nf, nv) the rows each force acts through
  Vec c_pos, c_vel, c_acc;  // (2 nc) each contact's (x, z): position, velocity, drift
  QPMat H, Hr, A, C;        // both stages' matrices (stage 2: Hr, gr, the physics rows of A)
  Vec g, gr, b, l, u;
  std::vector<TorqueRows> torque;
  std::vector<RangeRows> ranges;
  struct VaryingRows {
    int row, k, width;
    py::object fn;
  };
  std::vector<VaryingRows> varying;   // the limits whose rows come from Python at each tick
  py::object on_update = py::none();  // callable(q, v) at each update: the Python state's
  std::vector<int> limit_start, limit_dim_;
  std::vector<py::object> limit_keys, contact_keys;  // the result's dict keys (names)
  std::vector<int> force_start;                       // each contact's first force row in x
  int moment_row = -1;                                // x's row of the first moment, or -1
  Vec q_now, v_now;
  Vec x, tau, r, eq_res, y, dyn;  // the last solve's answer and scratch
  // stage 0 (wbc/backends/contact_base.py's EqualityStage): the KKT system of the equality-
  // constrained QP, its factorization, answer and stationarity residual
  Mat K;
  Vec kkt_rhs, kkt_z, kkt_dual;
  Eigen::PartialPivLU<Mat> kkt_lu;
  double pivot_ratio_min = 0.0;
  bool direct_answer = false;  // the last answer is stage 0's
  Vec z_last;                  // the inequality multipliers of the stage that answered last

  ContactStack(const ModelSpec &model, std::vector<TaskSpec> task_list, int n_eq_, int n_var_,
               double damping, std::vector<ContactSpec> contacts_, std::vector<int> unactuated_,
               double force_regularization, double hard_weight_,
               const SolverSettings &settings_, const SolverSettings &retry_,
               const SolverSettings &relaxed_,
               const std::vector<ContactLimitSpec> &limits, double active_tolerance,
               const py::dict &status_members, const std::vector<std::string> &limit_names,
               const std::vector<std::string> &contact_names, double pivot_ratio_min_)
      : core(model), tb(core.model, std::move(task_list), n_eq_, n_var_, damping),
        contacts(std::move(contacts_)), unactuated(std::move(unactuated_)), nv(core.model.nv),
        nf(force_dim(contacts)), n(nv + nf), n_task(n_eq_), n_u(int(unactuated.size())),
        n_c(2 * int(contacts.size())), n_phys(n_u + n_c), n_eqs(n_task + n_phys),
        n_in(limit_rows(limits)), n_params(tb.n_params + CONTACT_PARAMS * int(contacts.size())),
        force_reg(force_regularization), hard_weight(hard_weight_),
        active_tol(active_tolerance), settings(settings_), retry_settings(retry_),
        relaxed_settings(relaxed_),
        qp(n, n_eqs, n_in), qp2(n, n_eqs, n_in), qp_r(n, n_phys, n_in),
        qp_r2(n, n_phys, n_in) {
    read_statuses(status_members, statuses);
    core.drift_from_forces = true;
    if (contacts.empty()) throw std::invalid_argument("contacts: at least one");
    if (limit_names.size() != limits.size() || contact_names.size() != contacts.size())
      throw std::invalid_argument("limit_names, contact_names: one name per limit, per contact");
    for (const auto &name : limit_names) limit_keys.push_back(py::str(name));
    for (const auto &name : contact_names) contact_keys.push_back(py::str(name));
    for (int k = 0, row = nv; k < int(contacts.size()); ++k) {
      force_start.push_back(row);
      if (contacts[size_t(k)].moment && moment_row < 0) moment_row = row + 2;
      row += contacts[size_t(k)].moment ? 3 : 2;
    }
    if (!(force_reg >= 0.0) || !(hard_weight > 0.0) || !(active_tol >= 0.0))
      throw std::invalid_argument("force_regularization >= 0, hard_weight > 0, tolerance >= 0");
    for (const auto &c : contacts) {
      if (c.joint < 0 || c.joint >= int(core.model.njoints))
        throw std::invalid_argument("contact: parent joint out of range");
      placements.push_back(se3_from(c.placement));
      J6.push_back(J6Mat::Zero(6, nv));
    }
    std::vector<bool> is_unactuated(size_t(nv), false);
    for (int i : unactuated) {
      if (i < 0 || i >= nv || is_unactuated[size_t(i)])
        throw std::invalid_argument("unactuated rows: distinct velocity indices");
      is_unactuated[size_t(i)] = true;
    }
    for (int i = 0; i < nv; ++i)
      if (!is_unactuated[size_t(i)]) actuated.push_back(i);
    Jf = Mat::Zero(nf, nv);
    c_pos = c_vel = c_acc = Vec::Zero(n_c);
    H = Hr = QPMat::Zero(n, n);
    for (int i = nv; i < n; ++i) H(i, i) = force_reg;
    g = gr = Vec::Zero(n);
    A = QPMat::Zero(n_eqs, n);
    b = Vec::Zero(n_eqs);
    C = QPMat::Zero(n_in, n);
    l = u = Vec::Zero(n_in);
    int row = 0;
    for (const auto &spec : limits) {
      const int k = limit_dim(spec);
      limit_start.push_back(row);
      limit_dim_.push_back(k);
      if (const auto *c = std::get_if<LimitSpec>(&spec)) {
        if ((c->C.cols() != nv && c->C.cols() != n) || c->l.size() != k || c->u.size() != k)
          throw std::invalid_argument("limit rows: C (k, nv or nv + nf), l and u (k,) expected");
        C.block(row, 0, k, c->C.cols()) = c->C;
        l.segment(row, k) = c->l;
        u.segment(row, k) = c->u;
        if (!c->fn.is_none()) varying.push_back({row, k, int(c->C.cols()), c->fn});
      } else if (const auto *t = std::get_if<TorqueLimitSpec>(&spec)) {
        if (k != int(actuated.size()))
          throw std::invalid_argument("torque limit: one bound per actuated row expected");
        torque.push_back({row, t->bound});
      } else {
        const auto &jr = std::get<JointRangeLimitSpec>(spec);
        if (int(jr.vidx.size()) != k || jr.lower.size() != k || jr.upper.size() != k ||
            jr.vmax.size() != k || !(jr.rate > 0.0))
          throw std::invalid_argument("joint range limit: one index and bound per row, rate > 0");
        for (int i = 0; i < k; ++i) {
          if (jr.qidx[i] < 0 || jr.qidx[i] >= core.model.nq || jr.vidx[i] < 0 || jr.vidx[i] >= nv)
            throw std::invalid_argument("joint range limit: joint index out of range");
          C(row + i, jr.vidx[i]) = 1.0;
        }
        ranges.push_back({row, jr});
      }
      row += k;
    }
    x = Vec::Zero(n);
    pivot_ratio_min = pivot_ratio_min_;
    K = Mat::Zero(n + n_eqs, n + n_eqs);
    kkt_rhs = kkt_z = Vec::Zero(n + n_eqs);
    kkt_dual = Vec::Zero(n);
    kkt_lu = Eigen::PartialPivLU<Mat>(n + n_eqs);
    tau = Vec::Zero(nv);
    r = Vec::Zero(tb.n_rows);
    eq_res = Vec::Zero(n_eqs);
    y = Vec::Zero(n_in);
    dyn = Vec::Zero(nv);
    configure_qp(qp, settings, false);
    configure_qp(qp2, retry_settings, false, /*tuned=*/false);
    configure_qp(qp_r, relaxed_settings, false);
    configure_qp(qp_r2, relaxed_settings, false, /*tuned=*/false);
  }

  // the robot terms, then each contact's Jacobian rows, drift, position and velocity
  // (wbc.ContactState.update), all from computeAllTerms' data: its joint Jacobians, placements,
  // velocities and accelerations at zero q''
  void update(const CRef &q, const CRef &v) {
    core.update(q, v);
    q_now = q;
    v_now = v;
    constexpr auto LWA = pinocchio::LOCAL_WORLD_ALIGNED;
    int fr = 0;
    for (size_t k = 0; k < contacts.size(); ++k) {
      const auto joint = pinocchio::JointIndex(contacts[k].joint);
      const SE3 &placement = placements[k];
      pinocchio::getFrameJacobian(core.model, core.data, joint, placement, LWA, J6[k]);
      const auto vel = pinocchio::getFrameVelocity(core.model, core.data, joint, placement, LWA);
      const auto acc =
          pinocchio::getFrameClassicalAcceleration(core.model, core.data, joint, placement, LWA);
      const Eigen::Vector3d pos = core.data.oMi[joint].act(placement.translation());
      const int i = 2 * int(k);
      c_pos[i] = pos[0], c_pos[i + 1] = pos[2];
      c_vel[i] = vel.linear()[0], c_vel[i + 1] = vel.linear()[2];
      c_acc[i] = acc.linear()[0], c_acc[i + 1] = acc.linear()[2];
      Jf.row(fr) = J6[k].row(0);
      Jf.row(fr + 1) = J6[k].row(2);
      if (contacts[k].moment) Jf.row(fr + 2) = J6[k].row(4);
      fr += contacts[k].moment ? 3 : 2;
    }
    if (!on_update.is_none()) on_update(to_array(q_now), to_array(v_now));
  }

  // both stages' rows at the last update, the tasks' and the contacts' parameters p
  void assemble(const double *p) {
    const auto [h_changed, g_changed] = tb.assemble(core, q_now, v_now, p);
    const bool first = !assembled_once;
    if (h_changed || first) H.topLeftCorner(nv, nv) = tb.H;
    if (g_changed || first) g.head(nv) = tb.g;
    A.topLeftCorner(n_task, nv) = tb.rows_A.topRows(n_task);
    b.head(n_task) = tb.rows_b.head(n_task);
    const Data &d = core.data;
    // M_u q'' - J_f,u^T f = -h_u
    for (int i = 0; i < n_u; ++i) {
      const int j = unactuated[size_t(i)];
      A.row(n_task + i).head(nv) = d.M.row(j);
      A.row(n_task + i).tail(nf) = -Jf.col(j).transpose();
      b[n_task + i] = -d.nle[j];
    }
    // J_c q'' = a_des - J_c' v, a_des = -kp (p - p_ref) - kd p'
    const int rc = n_task + n_u;
    const double *cp = p + tb.n_params;
    for (size_t k = 0; k < contacts.size(); ++k, cp += CONTACT_PARAMS) {
      const int i = 2 * int(k);
      A.row(rc + i).head(nv) = J6[k].row(0);
      A.row(rc + i + 1).head(nv) = J6[k].row(2);
      double dx = 0.0, dz = 0.0;
      const double kp = cp[0], kd = cp[1];
      if (kp != 0.0 || kd != 0.0) {
        const bool has_ref = cp[2] != 0.0;
        const double rx = has_ref ? cp[3] : c_pos[i], rz = has_ref ? cp[4] : c_pos[i + 1];
        dx = -kp * (c_pos[i] - rx) - kd * c_vel[i];
        dz = -kp * (c_pos[i + 1] - rz) - kd * c_vel[i + 1];
      }
      b[rc + i] = dx - c_acc[i];
      b[rc + i + 1] = dz - c_acc[i + 1];
    }
    // torques: -bound - S h <= S [M, -J_f^T] x <= bound - S h
    for (const auto &t : torque) {
      for (int i = 0; i < int(actuated.size()); ++i) {
        const int j = actuated[size_t(i)], row = t.row + i;
        C.row(row).head(nv) = d.M.row(j);
        C.row(row).tail(nf) = -Jf.col(j).transpose();
        l[row] = -t.bound[i] - d.nle[j];
        u[row] = t.bound[i] - d.nle[j];
      }
    }
    // joint ranges: the tighter of the position barrier and the velocity barrier
    for (const auto &rg : ranges) {
      const auto &s = rg.spec;
      const double k = s.rate;
      for (int i = 0; i < int(s.qidx.size()); ++i) {
        const double qi = q_now[s.qidx[size_t(i)]], vi = v_now[s.vidx[size_t(i)]];
        const double up = std::min(k * k * (s.upper[i] - qi) - 2.0 * k * vi, k * (s.vmax[i] - vi));
        const double lo =
            std::max(-k * k * (qi - s.lower[i]) - 2.0 * k * vi, -k * (s.vmax[i] + vi));
        l[rg.row + i] = lo;
        u[rg.row + i] = up;
      }
    }
    for (const auto &lim : varying) write_limit_rows(lim.fn, lim.row, lim.k, lim.width, C, l, u);
    assembled_once = true;
  }

  // one stage: build (cold) or update and warm-start, solve; the answer into x. A failed
  // stage's object is rebuilt cold at its next solve (wbc.solver.ProxQPSolver.reset). Returns
  // whether it solved (ProxSuite solved, finite answer), with its raw status and iterations.
  // Without Ruiz equilibration; tuned: the settings' rho and mu, else ProxSuite's defaults
  // (wbc/backends/contact_python.py says what was measured).
  bool run(QP &p, bool &ready, const SolverSettings &s, int n_eq_rows, const QPMat &Hs,
           const Vec &gs, pqp::QPSolverOutput &raw, int &iterations, bool tuned) {
    return run_rows(p, ready, s, A.bottomRows(n_eq_rows), b.tail(n_eq_rows), Hs, gs, raw,
                    iterations, tuned);
  }

  bool run_rows(QP &p, bool &ready, const SolverSettings &s, const Eigen::Ref<const QPMat> &As,
                const Eigen::Ref<const Vec> &bs, const QPMat &Hs, const Vec &gs,
                pqp::QPSolverOutput &raw, int &iterations, bool tuned) {
    const int n_eq_rows = int(As.rows());
    using OM = proxsuite::optional<Eigen::Ref<const QPMat>>;
    using OV = proxsuite::optional<Eigen::Ref<const Vec>>;
    const OM Cs = n_in > 0 ? OM(C) : OM(proxsuite::nullopt);
    const OV ls = n_in > 0 ? OV(l) : OV(proxsuite::nullopt);
    const OV us = n_in > 0 ? OV(u) : OV(proxsuite::nullopt);
    if (!ready) {
      p.init(Hs, gs, As, bs, Cs, ls, us, /*compute_preconditioner=*/false);
      p.solve();
      // warm start only once a previous result exists (ProxSuite 0.8 crashes otherwise)
      p.settings.initial_guess = pqp::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
      ready = true;
    } else {
      p.update(Hs, gs, As, bs, Cs, ls, us);
      p.solve();
    }
    raw = p.results.info.status;
    iterations = int(p.results.info.iter);
    x = p.results.x;
    z_last = p.results.z;
    const bool ok = (raw == pqp::QPSolverOutput::PROXQP_SOLVED ||
                     raw == pqp::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE) &&
                    std::isfinite(x.dot(x * 0.0));
    if (!ok) {
      p = QP(n, n_eq_rows, n_in);
      ready = false;
      configure_qp(p, s, false, tuned);
    }
    return ok;
  }

  // stage 1's equality rows reduced to independent ones (an SVD: diag(s) V^T x = U^T b, the
  // same points), in A_ind, b_ind; returns their rank, n_eqs where they are independent
  // (A_ind unused), -1 where they are inconsistent
  struct ReducedQP {
    std::unique_ptr<QP> qp, qp2;
    bool ready = false, ready2 = false;
  };
  std::map<int, ReducedQP> reduced;
  QPMat A_ind;
  Vec b_ind;

  int independent_rows() {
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

  ReducedQP &reduced_qp(int rank) {
    ReducedQP &red = reduced[rank];
    if (!red.qp) {
      red.qp = std::make_unique<QP>(n, rank, n_in);
      red.qp2 = std::make_unique<QP>(n, rank, n_in);
      configure_qp(*red.qp, settings, false, true);
      configure_qp(*red.qp2, retry_settings, false, false);
    }
    return red;
  }

  // ProxSuite's answer solved again on its active face where KKT certifies it (_faces.hpp,
  // wbc/certify.py): exact and canonical instead of a point within ProxSuite's tolerance
  void certify(const QPMat &Hs, const Vec &gs, int n_eq_rows) {
    if (n_in == 0) return;
    const Mat As = A.bottomRows(n_eq_rows);
    const Vec bs = b.tail(n_eq_rows);
    const Mat Hm = Hs, Cm = C;
    const double g_max = gs.size() ? gs.cwiseAbs().maxCoeff() : 0.0;
    const faces::FaceProblem p{Hm, gs, As, bs, Cm, l, u, settings.eps_abs, g_max};
    faces::certified_face(p, z_last, x);
  }

  // stage 2's objective: the hard tasks' rows weighted by hard_weight, all of it divided by
  // hard_weight (the same minimizer): wbc/backends/contact_python.py says why
  void relax() {
    const auto At = A.topLeftCorner(n_task, nv);
    const double inv_w = 1.0 / hard_weight;
    Hr = H * inv_w;
    Hr.topLeftCorner(nv, nv).noalias() += At.transpose() * At;
    gr = g * inv_w;
    gr.head(nv).noalias() -= At.transpose() * b.head(n_task);
  }

  // whether every equality row is met to the tolerance (wbc.solver.ProxQPSolver.hard_rows_met)
  bool hard_rows_met() {
    if (n_eqs == 0) return true;
    eq_res.noalias() = A * x;
    eq_res -= b;
    const double b_max = std::max(1.0, b.cwiseAbs().maxCoeff());
    return eq_res.cwiseAbs().maxCoeff() <= settings.hard_residual_factor * settings.eps_abs * b_max;
  }

  // stage 0: the equality-constrained optimum by one KKT solve; where it meets every limit it
  // is the QP's answer (wbc/backends/contact_base.py's EqualityStage says why and when)
  // ---- strict levels (wbc/hqp.py's method, for levels of equality tasks over the limits):
  // the equalities eliminated by SVDs, a level's least-squares point where it keeps the limits,
  // else the face the point is at (certified by the KKT conditions), else ProxSuite, polished
  struct LevelQP {
    std::unique_ptr<QP> qp;
    bool ready = false;
  };
  std::vector<std::vector<int>> lv_rows;
  std::vector<Vec> lv_w;
  Mat lv_extra;  // the last level's damping and force-regularization rows (identity rows)
  Vec lv_extra_w;
  std::map<std::tuple<int, int, bool, bool>, LevelQP> lv_qps;
  std::vector<double> lv_residual;
  std::vector<int> lv_iterations, lv_met;
  static constexpr double kLevelEps = 1e-9, kPolish = 1e-7, kFeasibleInf = 1e-14;

  void set_levels(const std::vector<std::vector<int>> &rows, const std::vector<Vec> &w,
                  double damping, double fr) {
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

  bool rows_within(const Mat &R, const Vec &lo, const Vec &up, const Vec &w, double eps) const {
    const Vec yw = R * w;
    for (Eigen::Index i = 0; i < yw.size(); ++i) {
      if (yw[i] < lo[i] - eps * std::max(1.0, std::abs(lo[i]))) return false;
      if (yw[i] > up[i] + eps * std::max(1.0, std::abs(up[i]))) return false;
    }
    return true;
  }

  // the least-squares point of |M w + f| with the marked rows at their bounds, nearest w_near
  // along what stays free; false: the face is empty
  bool face(const Mat &M, const Vec &f, const Mat &R, const Vec &lo, const Vec &up,
            const std::vector<char> &at_lo, const std::vector<char> &at_up, const Vec &w_near,
            Vec &w, double m_scale, double r_scale) const {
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
  std::pair<Vec, bool> polish(const Mat &M, const Vec &f, const Mat &R, const Vec &lo,
                              const Vec &up, const Vec &w_qp, const Vec *duals, double m_scale,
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
  py::object solve_levels() {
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
                SolverSettings s = settings;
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

  bool direct_only = false;  // stage 0 alone (wbc/backends/contact_strict.py)

  bool direct() {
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

  py::object solve_current(const double *params) {
    assemble(params);
    const auto start = std::chrono::steady_clock::now();
    pqp::QPSolverOutput raw = pqp::QPSolverOutput::PROXQP_SOLVED;
    int iterations = 0;
    SolveStatus status = SolveStatus::SOLVED;
    direct_answer = direct();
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
    // stage 1 with the settings, then with ProxSuite's defaults (wbc/backends/contact_python.py)
    // on independent equality rows (ContactPythonBackend._independent); none: inconsistent
    status = SolveStatus::LEAST_SQUARES;
    const int rank = independent_rows();
    for (int attempt = 0; rank >= 0 && attempt < 2; ++attempt) {
      const bool tuned = attempt == 0;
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
        status = SolveStatus::SOLVED;
        certify(H, g, n_eqs);
        break;
      }
    }
    if (status != SolveStatus::SOLVED) {
      relax();
      // infeasible only when both settings fail (wbc/backends/contact_python.py)
      if (!run(qp_r, qp_r_ready, relaxed_settings, n_phys, Hr, gr, raw, iterations, true) &&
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

  // the result's terms at x: task residual, torques, dynamics residual, limit rows' activity
  py::object answer(SolveStatus status, pqp::QPSolverOutput raw, int iterations, double us) {
    const Data &d = core.data;
    const auto qdd = x.head(nv);
    const auto f = x.tail(nf);
    r.noalias() = tb.rows_A * qdd;
    r -= tb.rows_b;
    tau.setZero();
    for (int j : actuated) tau[j] = d.M.row(j).dot(qdd) - Jf.col(j).dot(f) + d.nle[j];
    dyn.noalias() = d.M * qdd;
    dyn += d.nle;
    dyn -= tau;
    dyn.noalias() -= Jf.transpose() * f;
    const double dyn_res = nv > 0 ? dyn.cwiseAbs().maxCoeff() : 0.0;
    double violation = 0.0;
    PyObject *active = PyTuple_New(Py_ssize_t(limit_start.size()));
    if (!active) throw py::error_already_set();
    if (n_in > 0) y.noalias() = C * x;
    for (size_t k = 0; k < limit_start.size(); ++k) {
      long count = 0;
      for (int i = limit_start[k]; i < limit_start[k] + limit_dim_[k]; ++i) {
        // wbc.contact_qp's _at_bound, on either side
        const bool at_l = std::isfinite(l[i]) &&
                          y[i] - l[i] <= active_tol * std::max(1.0, std::abs(l[i]));
        const bool at_u = std::isfinite(u[i]) &&
                          u[i] - y[i] <= active_tol * std::max(1.0, std::abs(u[i]));
        count += (at_l || at_u) ? 1 : 0;
        violation = std::max(violation, std::max(l[i] - y[i], y[i] - u[i]));
      }
      PyTuple_SET_ITEM(active, Py_ssize_t(k), PyLong_FromLong(count));
    }
    PyObject *out = PyStructSequence_New(contact_solution_type);
    if (!out) {
      Py_DECREF(active);
      throw py::error_already_set();
    }
    PyStructSequence_SetItem(out, 0, to_array(x).release().ptr());
    PyStructSequence_SetItem(out, 1, to_array(tau).release().ptr());
    PyStructSequence_SetItem(out, 2, to_array(r).release().ptr());
    PyStructSequence_SetItem(out, 3, statuses[int(status)].inc_ref().ptr());
    PyStructSequence_SetItem(out, 4, direct_answer ? kkt_status() : status_str(int(raw)));
    PyStructSequence_SetItem(out, 5, PyLong_FromLong(iterations));
    PyStructSequence_SetItem(out, 6, PyFloat_FromDouble(us));
    PyStructSequence_SetItem(out, 7, active);
    PyStructSequence_SetItem(out, 8, PyFloat_FromDouble(violation));
    PyStructSequence_SetItem(out, 9, PyFloat_FromDouble(dyn_res));
    PyStructSequence_SetItem(out, 10, to_array(Vec(qdd)).release().ptr());
    py::dict forces, by_name;
    for (size_t k = 0; k < contacts.size(); ++k)
      forces[contact_keys[k]] = to_array(Vec(x.segment(force_start[k], contacts[k].moment ? 3 : 2)));
    for (size_t k = 0; k < limit_keys.size(); ++k)
      by_name[limit_keys[k]] = py::reinterpret_borrow<py::object>(PyTuple_GET_ITEM(active, Py_ssize_t(k)));
    PyStructSequence_SetItem(out, 11, forces.release().ptr());
    PyStructSequence_SetItem(out, 12, by_name.release().ptr());
    PyStructSequence_SetItem(out, 13, PyFloat_FromDouble(moment_row < 0 ? 0.0 : x[moment_row]));
    const auto &com = d.com[0], &vcom = d.vcom[0];
    PyStructSequence_SetItem(out, 14, py::make_tuple(com[0], com[1], com[2]).release().ptr());
    PyStructSequence_SetItem(out, 15, py::make_tuple(vcom[0], vcom[1], vcom[2]).release().ptr());
    return py::reinterpret_steal<py::object>(out);
  }
};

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

  // _Phase._rk4, operation for operation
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

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "Compiled backend of wbc.QPController, wbc.ContactQPController and the RK4 step";
  // the interface wbc/_compiled.py and wbc/backends/compiled.py expect (the specs, parameter layout,
  // result tuples); bump on any change so that a stale build is not used
  m.attr("API_VERSION") = 10;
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
      .value("PYTHON", TaskKind::PYTHON);
  py::class_<Parameter>(m, "Parameter", "A per-tick task parameter: its attribute name")
      .def_readonly("name", &Parameter::name)
      .def_readonly("per_row", &Parameter::per_row);
  m.def("parameter_names", &parameter_names, py::arg("kind"),
        "The per-tick parameters of a kind, in the order the stack reads them");
  py::class_<TaskSpec>(m, "TaskSpec", "One task of a compiled stack")
      .def(py::init([](TaskKind kind, int dim, double weight, bool constant_matrix,
                       bool constant, int axis, std::vector<int> qidx, std::vector<int> vidx,
                       std::optional<Mat> A, std::optional<Vec> b, py::object fn) {
             TaskSpec s;
             s.kind = kind, s.dim = dim, s.weight = weight;
             s.constant_matrix = constant_matrix, s.constant = constant, s.axis = axis;
             s.qidx = std::move(qidx), s.vidx = std::move(vidx);
             s.A = std::move(A), s.b = std::move(b), s.fn = std::move(fn);
             return s;
           }),
           py::kw_only(), py::arg("kind"), py::arg("dim"), py::arg("weight"),
           py::arg("constant_matrix"), py::arg("constant"), py::arg("axis") = 0,
           py::arg("qidx") = std::vector<int>{}, py::arg("vidx") = std::vector<int>{},
           py::arg("A") = py::none(), py::arg("b") = py::none(), py::arg("fn") = py::none())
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
                       double eps_dual_inf, double mu_in, double eps_primal_inf) {
             return SolverSettings{eps_abs,      max_iter, rho,  mu_eq, factor,
                                   eps_dual_inf, mu_in,    eps_primal_inf};
           }),
           py::kw_only(), py::arg("eps_abs"), py::arg("max_iter"), py::arg("rho"),
           py::arg("mu_eq"), py::arg("hard_residual_factor"), py::arg("eps_dual_inf"),
           py::arg("mu_in"), py::arg("eps_primal_inf"))
      .def_readonly("eps_abs", &SolverSettings::eps_abs)
      .def_readonly("max_iter", &SolverSettings::max_iter)
      .def_readonly("rho", &SolverSettings::rho)
      .def_readonly("mu_eq", &SolverSettings::mu_eq)
      .def_readonly("hard_residual_factor", &SolverSettings::hard_residual_factor)
      .def_readonly("eps_dual_inf", &SolverSettings::eps_dual_inf)
      .def_readonly("mu_in", &SolverSettings::mu_in)
      .def_readonly("eps_primal_inf", &SolverSettings::eps_primal_inf);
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
             int n_base) {
            // sim.controllers.FlightController + wbc.flight_accelerations: joint PD, base
            // accelerations from the unactuated rows H_bb qdd_b = -(H_bj qdd_j + h_b), torques
            const int nv = c.model.nv, nj = nv - n_base;
            c.check(q, v);
            if (n_base < 0 || n_base > nv || posture.size() != nj) throw BadState("shape");
            const Vec jq = kp * (posture - q.tail(nj)) - kd * v.tail(nj);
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
          py::arg("n_base") = 3, "flight (qdd, tau): joint PD, base from the unactuated rows")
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
                       py::object gather, int count) {
             return ParameterSource{std::move(obj),   std::move(fields), std::move(mapping),
                                    std::move(keys),  std::move(point),  point_dim,
                                    std::move(gather), count};
           }),
           py::kw_only(), py::arg("obj"), py::arg("fields"), py::arg("mapping") = py::none(),
           py::arg("keys") = std::vector<py::object>(), py::arg("point") = py::none(),
           py::arg("point_dim") = 0, py::arg("gather"), py::arg("count"));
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

  // the contact stack (wbc.ContactQPController's compiled backend)
  py::class_<ContactSpec>(m, "ContactSpec",
                          "A point contact: its frame's parent joint and placement, moment")
      .def(py::init([](int joint, Eigen::Matrix4d placement, bool moment) {
             return ContactSpec{joint, placement, moment};
           }),
           py::kw_only(), py::arg("joint"), py::arg("placement"), py::arg("moment"))
      .def_readonly("joint", &ContactSpec::joint)
      .def_readonly("placement", &ContactSpec::placement)
      .def_readonly("moment", &ContactSpec::moment);
  m.def("contact_parameter_names", &contact_parameter_names,
        "The per-tick parameters of a contact, in the order the contact stack reads them");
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
            if (k < 0 || 2 * k >= s.n_c) throw std::invalid_argument("contact index");
            return py::make_tuple(s.c_pos[2 * k], s.c_pos[2 * k + 1]);
          },
          py::arg("k"), "contact k's (x, z) at the last update [m]")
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

  py::class_<Integrator>(m, "Integrator", "RK4 with ABA, torque held (the simulator's step)")
      .def(py::init<const ModelSpec &>(), py::arg("model"))
      .def("step", &Integrator::step, py::arg("q"), py::arg("v"), py::arg("tau"), py::arg("h"),
           py::arg("substeps"), py::arg("a") = py::none(),
           "substeps RK4 steps of h / substeps: (q, v)");
}
