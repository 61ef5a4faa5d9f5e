// wbc._core: the compiled backend of wbc.QPController and of the simulator's RK4 step.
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
#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/rnea.hpp>

#include <proxsuite/proxqp/dense/dense.hpp>

#include <Eigen/LU>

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
#include <vector>

namespace pinocchio {
// The joints a model description can name: R{X,Y,Z}, P{X,Y,Z} and a composite of them (the
// flight model's planar base). Mimic is in the variant only because Pinocchio's algorithms
// query it by type.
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
  typedef JointModelCompositeTpl<Scalar, Options, JumperJointCollectionTpl> JointModelComposite;
  typedef JointModelMimicTpl<Scalar, Options, JumperJointCollectionTpl> JointModelMimic;
  typedef boost::variant<JointModelRX, JointModelRY, JointModelRZ, JointModelPX, JointModelPY,
                         JointModelPZ, boost::recursive_wrapper<JointModelComposite>,
                         boost::recursive_wrapper<JointModelMimic>>
      JointModelVariant;
  typedef JointDataRevoluteTpl<Scalar, Options, 0> JointDataRX;
  typedef JointDataRevoluteTpl<Scalar, Options, 1> JointDataRY;
  typedef JointDataRevoluteTpl<Scalar, Options, 2> JointDataRZ;
  typedef JointDataPrismaticTpl<Scalar, Options, 0> JointDataPX;
  typedef JointDataPrismaticTpl<Scalar, Options, 1> JointDataPY;
  typedef JointDataPrismaticTpl<Scalar, Options, 2> JointDataPZ;
  typedef JointDataCompositeTpl<Scalar, Options, JumperJointCollectionTpl> JointDataComposite;
  typedef JointDataMimicTpl<Scalar, Options, JumperJointCollectionTpl> JointDataMimic;
  typedef boost::variant<JointDataRX, JointDataRY, JointDataRZ, JointDataPX, JointDataPY,
                         JointDataPZ, boost::recursive_wrapper<JointDataComposite>,
                         boost::recursive_wrapper<JointDataMimic>>
      JointDataVariant;
};
}  // namespace pinocchio

namespace {

namespace py = pybind11;
namespace pqp = proxsuite::proxqp;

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

template <typename F>
void with_simple_joint(const std::string &type, F &&f) {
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
        with_simple_joint(sub.type, [&](const auto &jm) {
          composite.addJoint(jm, se3_from(sub.placement));
        });
      if (composite.joints.empty())
        throw std::invalid_argument("joint " + j.name + ": empty composite");
      id = model.addJoint(pinocchio::JointIndex(j.parent), JointModel(composite), placement,
                          j.name);
    } else {
      with_simple_joint(j.type, [&](const auto &jm) {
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
    } else {
      pinocchio::computeCentroidalMomentumTimeVariation(model, data, q, v, zero_v);
      drift = data.dhg.toVector();
    }
    com_drift = drift.head<3>() * inv_mass;
  }
};

// -- the task stack ------------------------------------------------------------------------
// The kinds of task whose rows are computed here; any task whose rows are constant (couplings)
// is CONSTANT, its rows given once by Python.
enum class TaskKind { COM = 0, ZMP = 1, POSTURE = 2, CONSTANT = 3 };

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
  // filled by the stack
  int row = 0;    // first row in the stacked rows
  int param = 0;  // first parameter in the per-tick parameter vector
};

// A limit whose rows l <= C x <= u are constant (wbc.limits.Limit with constant = True).
struct LimitSpec {
  Mat C;
  Vec l, u;
};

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
};

enum class SolveStatus { SOLVED = 0, LEAST_SQUARES = 1, NOT_CONVERGED = 2, INFEASIBLE = 3 };

const char *status_name(int s);

// ProxSuite's status name as a new reference to a Python str (made once per status and kept
// for the process: no Python object is released after the interpreter's end)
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

struct Stack {
  Core core;
  int nv, n_eq, n_var, n_rows, n_params, n_in;
  std::vector<TaskSpec> tasks;
  RowMat rows_A;
  Vec rows_b, weights, neg_weights_soft;
  QPMat H_fixed, H;
  Vec g;
  QPMat C_in;  // the limits' rows, stacked (constant)
  Vec l_in, u_in;
  bool g_varies = false;
  SolverSettings settings;
  py::object statuses[4];  // the wbc.solver.SolveStatus members, in SolveStatus's order
  Vec x, tau, r;           // the last solve's answer
  pqp::dense::QP<double> qp, qp_ls;
  bool qp_ready = false, qp_ls_ready = false, assembled_once = false;

  // n_eq: rows of the hard tasks; n_var: n_eq + the rows of the soft tasks whose matrix varies
  // (wbc.formulation.StackLayout)
  Stack(const ModelSpec &model, std::vector<TaskSpec> task_list, int n_eq_, int n_var_,
        double damping, const SolverSettings &settings_, const std::vector<LimitSpec> &limits,
        const py::dict &status_members)
      : core(model), nv(core.model.nv), n_eq(n_eq_), n_var(n_var_), n_rows(0), n_params(0),
        n_in(stacked_rows(limits)), tasks(std::move(task_list)), settings(settings_),
        qp(nv, n_eq_, n_in), qp_ls(nv, n_eq_, n_in) {
    const char *names[4] = {"SOLVED", "LEAST_SQUARES", "NOT_CONVERGED", "INFEASIBLE"};
    for (int k = 0; k < 4; ++k) {
      if (!status_members.contains(names[k]))
        throw std::invalid_argument(std::string("statuses: no ") + names[k]);
      statuses[k] = status_members[names[k]];
    }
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
      r += int(k);
    }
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
            if (s.qidx[k] < 0 || s.qidx[k] >= core.model.nq || s.vidx[k] < 0 || s.vidx[k] >= nv)
              throw std::invalid_argument("posture task: joint index out of range");
          break;
        case TaskKind::CONSTANT:
          if (!s.constant || !s.A || !s.b)
            throw std::invalid_argument("constant task: rows A and b expected");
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
    configure();
  }

  // wbc.solver.proxsuite_qp: the main QP with the settings' rho and mu_eq, the fallback
  // (primal infeasibility solving) with ProxSuite's defaults
  void configure() {
    for (auto *p : {&qp, &qp_ls}) {
      p->settings.eps_abs = settings.eps_abs;
      p->settings.eps_rel = 0.0;
      p->settings.max_iter = settings.max_iter;
      p->settings.verbose = false;
      p->settings.eps_dual_inf = settings.eps_dual_inf;
    }
    qp.settings.primal_infeasibility_solving = false;
    qp.settings.default_rho = settings.rho;
    qp.settings.default_mu_eq = settings.mu_eq;
    qp.settings.default_mu_in = settings.mu_in;
    qp_ls.settings.primal_infeasibility_solving = true;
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

  // fill the varying rows from the state and the task parameters; returns (h, g changed)
  std::pair<bool, bool> assemble(const double *p) {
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
          const Vec &q = q_now, &v = v_now;
          for (int k = 0; k < s.dim; ++k)
            rows_b[s.row + k] = kp * (tp[2 + k] - q[s.qidx[k]]) - kd * v[s.vidx[k]];
          break;
        }
        default:
          break;
      }
    }
    const bool h_changed = n_var > n_eq;
    if (h_changed) {
      const auto S = rows_A.middleRows(n_eq, n_var - n_eq);
      const Vec wv = weights.segment(n_eq, n_var - n_eq);
      H = H_fixed;
      H.noalias() += S.transpose() * (wv.asDiagonal() * S);
    }
    if (g_varies || !assembled_once) {
      const Vec wb = neg_weights_soft.cwiseProduct(rows_b.tail(n_rows - n_eq));
      g.noalias() = rows_A.bottomRows(n_rows - n_eq).transpose() * wb;
    }
    assembled_once = true;
    return {h_changed, g_varies};
  }

  pqp::dense::QP<double> &solve_with(bool ls, bool h_changed, bool g_changed) {
    auto &p = ls ? qp_ls : qp;
    bool &ready = ls ? qp_ls_ready : qp_ready;
    const QPMat A = rows_A.topRows(n_eq);
    const Vec b = rows_b.head(n_eq);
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
    // the limits are constant: ProxSuite keeps C, l, u from init
    p.update(h_changed ? OM(H) : OM(proxsuite::nullopt), g_changed ? OV(g) : OV(proxsuite::nullopt),
             A, b, proxsuite::nullopt, proxsuite::nullopt, proxsuite::nullopt);
    p.solve();
    return p;
  }

  Vec q_now, v_now;

  void update(const CRef &q, const CRef &v) {
    core.update(q, v);
    q_now = q;
    v_now = v;
  }

  // status as wbc.solver: SOLVED, else LEAST_SQUARES (the fallback answered, or the hard rows
  // are not met to the tolerance), NOT_CONVERGED (iteration limit), INFEASIBLE
  py::object solve_current(const double *params) {
    auto [h_changed, g_changed] = assemble(params);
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
    r.noalias() = rows_A * x;
    r -= rows_b;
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
        const double b_max = std::max(1.0, rows_b.head(n_eq).cwiseAbs().maxCoeff());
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

py::tuple feedback_tuple(const Core &c) {
  const auto &com = c.data.com[0], &vcom = c.data.vcom[0];
  const auto hg = c.data.hg.toVector();
  return py::make_tuple(py::make_tuple(com[0], com[1], com[2]),
                        py::make_tuple(vcom[0], vcom[1], vcom[2]),
                        py::make_tuple(hg[0], hg[1], hg[2], hg[3], hg[4], hg[5]));
}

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
  m.doc() = "Compiled backend of wbc.QPController and of the simulator's RK4 step";
  // the interface wbc/_compiled.py and wbc/backends/compiled.py expect (the specs, parameter layout,
  // result tuples); bump on any change so that a stale build is not used
  m.attr("API_VERSION") = 3;
  py::register_exception<BadState>(m, "BadState", PyExc_ValueError);

  py::class_<SubJointSpec>(m, "SubJointSpec", "A joint of a composite: type and placement")
      .def(py::init<std::string, Eigen::Matrix4d>(), py::arg("type"), py::arg("placement"))
      .def_readonly("type", &SubJointSpec::type)
      .def_readonly("placement", &SubJointSpec::placement);
  py::class_<JointSpec>(m, "JointSpec", "One joint of a model description and its body")
      .def(py::init([](int parent, std::string type, Eigen::Matrix4d placement, double mass,
                       Eigen::Vector3d lever, Eigen::Matrix3d inertia, std::string name,
                       std::vector<SubJointSpec> subjoints) {
             return JointSpec{parent,  std::move(type), placement,           mass,
                              lever,   inertia,         std::move(name),     std::move(subjoints)};
           }),
           py::kw_only(), py::arg("parent"), py::arg("type"), py::arg("placement"),
           py::arg("mass"), py::arg("lever"), py::arg("inertia"), py::arg("name"),
           py::arg("subjoints") = std::vector<SubJointSpec>{})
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
      .value("CONSTANT", TaskKind::CONSTANT);
  py::class_<Parameter>(m, "Parameter", "A per-tick task parameter: its attribute name")
      .def_readonly("name", &Parameter::name)
      .def_readonly("per_row", &Parameter::per_row);
  m.def("parameter_names", &parameter_names, py::arg("kind"),
        "The per-tick parameters of a kind, in the order the stack reads them");
  py::class_<TaskSpec>(m, "TaskSpec", "One task of a compiled stack")
      .def(py::init([](TaskKind kind, int dim, double weight, bool constant_matrix,
                       bool constant, int axis, std::vector<int> qidx, std::vector<int> vidx,
                       std::optional<Mat> A, std::optional<Vec> b) {
             TaskSpec s;
             s.kind = kind, s.dim = dim, s.weight = weight;
             s.constant_matrix = constant_matrix, s.constant = constant, s.axis = axis;
             s.qidx = std::move(qidx), s.vidx = std::move(vidx);
             s.A = std::move(A), s.b = std::move(b);
             return s;
           }),
           py::kw_only(), py::arg("kind"), py::arg("dim"), py::arg("weight"),
           py::arg("constant_matrix"), py::arg("constant"), py::arg("axis") = 0,
           py::arg("qidx") = std::vector<int>{}, py::arg("vidx") = std::vector<int>{},
           py::arg("A") = py::none(), py::arg("b") = py::none())
      .def_readonly("kind", &TaskSpec::kind)
      .def_readonly("dim", &TaskSpec::dim)
      .def_readonly("weight", &TaskSpec::weight)
      .def_readonly("row", &TaskSpec::row)
      .def_readonly("param", &TaskSpec::param);
  py::class_<LimitSpec>(m, "LimitSpec", "A constant limit's rows l <= C x <= u")
      .def(py::init([](Mat C, Vec l, Vec u) { return LimitSpec{std::move(C), std::move(l), std::move(u)}; }),
           py::kw_only(), py::arg("C"), py::arg("l"), py::arg("u"));
  py::class_<SolverSettings>(m, "SolverSettings", "wbc.solver.SolverSettings, handed over")
      .def(py::init([](double eps_abs, int max_iter, double rho, double mu_eq, double factor,
                       double eps_dual_inf, double mu_in) {
             return SolverSettings{eps_abs, max_iter, rho, mu_eq, factor, eps_dual_inf, mu_in};
           }),
           py::kw_only(), py::arg("eps_abs"), py::arg("max_iter"), py::arg("rho"),
           py::arg("mu_eq"), py::arg("hard_residual_factor"), py::arg("eps_dual_inf"),
           py::arg("mu_in"))
      .def_readonly("eps_abs", &SolverSettings::eps_abs)
      .def_readonly("max_iter", &SolverSettings::max_iter)
      .def_readonly("rho", &SolverSettings::rho)
      .def_readonly("mu_eq", &SolverSettings::mu_eq)
      .def_readonly("hard_residual_factor", &SolverSettings::hard_residual_factor)
      .def_readonly("eps_dual_inf", &SolverSettings::eps_dual_inf)
      .def_readonly("mu_in", &SolverSettings::mu_in);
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

  py::class_<Stack>(m, "Stack", "A task stack solved as one ProxSuite dense QP")
      .def(py::init<const ModelSpec &, std::vector<TaskSpec>, int, int, double,
                    const SolverSettings &, const std::vector<LimitSpec> &, const py::dict &>(),
           py::kw_only(), py::arg("model"), py::arg("tasks"), py::arg("n_eq"), py::arg("n_var"),
           py::arg("damping"), py::arg("settings"), py::arg("limits"), py::arg("statuses"))
      .def_readonly("n_params", &Stack::n_params)
      .def_readonly("tasks", &Stack::tasks)
      .def(
          "solve",
          [](Stack &s, const InArray &q, const InArray &v, const py::handle &params) {
            thread_local std::vector<double> buf;
            read_params(params, buf, s.n_params);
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
            read_params(params, buf, s.n_params);
            return s.solve_current(buf.data());
          },
          py::arg("params"), "solve at the state of the last update")
      .def("problem", [](const Stack &s) {
        py::dict out;  // wbc.formulation.QPProblem's fields
        out["H"] = Mat(s.H);
        out["g"] = Vec(s.g);
        out["A"] = Mat(s.rows_A.topRows(s.n_eq));
        out["b"] = Vec(s.rows_b.head(s.n_eq));
        if (s.n_in > 0) {
          out["C"] = Mat(s.C_in);
          out["l"] = Vec(s.l_in);
          out["u"] = Vec(s.u_in);
        }
        return out;
      });

  py::class_<Integrator>(m, "Integrator", "RK4 with ABA, torque held (the simulator's step)")
      .def(py::init<const ModelSpec &>(), py::arg("model"))
      .def("step", &Integrator::step, py::arg("q"), py::arg("v"), py::arg("tau"), py::arg("h"),
           py::arg("substeps"), py::arg("a") = py::none(),
           "substeps RK4 steps of h / substeps: (q, v)");
}
