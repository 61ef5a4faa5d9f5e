// The tasks of a stack (wbc/tasks/, laid out as wbc/formulation.py does): TaskKind, the
// per-tick Parameter names of a kind, TaskSpec, and TaskBlock, the task rows and the Hessian
// and gradient they give, which Stack and ContactStack share.
#pragma once

#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/spatial.hpp>

#include "common.hpp"
#include "core.hpp"
#include "user_rows.hpp"

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace {

// -- the task stack ------------------------------------------------------------------------
// The kinds of task whose rows are computed here; any task whose rows are constant (couplings)
// is CONSTANT, its rows given once by Python; any other task (a user's wbc.Task subclass) is
// PYTHON: its rows come from its callable at each tick, inside this stack (the extension point).
enum class TaskKind {
  COM = 0,
  ZMP = 1,
  POSTURE = 2,
  CONSTANT = 3,
  PYTHON = 4,
  FRAME = 5,     // wbc.FrameTask: a frame's pose (LOCAL, log6), position or orientation (world)
  MOMENTUM = 6,  // wbc.AngularMomentumTask: the centroidal angular momentum's rate
  JOINT = 7,     // wbc.JointTask: 1-DoF joints tracking a trajectory (position, velocity, acc.)
};

// FRAME's modes (TaskSpec.mode)
enum FrameMode { FRAME_POSE = 0, FRAME_POSITION = 1, FRAME_ORIENTATION = 2 };
constexpr int FRAME_REFERENCE = 24;  // position 3, rotation 9 (row-major), velocity 6, acc. 6

// The per-tick parameters of a kind, in the order assemble() reads them. A name with
// per_row = true stands for `dim` values (one per row of the task), else for `count` values.
struct Parameter {
  std::string name;
  bool per_row = false;
  int count = 1;
};

std::vector<Parameter> parameter_names(TaskKind kind) {
  switch (kind) {
    case TaskKind::COM:  // per axis: accelerations, positions, velocities (wbc.ComTask._values)
      return {{"kp"},
              {"kd"},
              {"acceleration_values", true},
              {"position_values", true},
              {"velocity_values", true}};
    case TaskKind::ZMP:
      return {{"point"}, {"ground_height"}};
    case TaskKind::POSTURE:
      return {{"kp"}, {"kd"}, {"reference_values", true}};
    case TaskKind::FRAME:
      return {{"kp"}, {"kd"}, {"reference_values", false, FRAME_REFERENCE}};
    case TaskKind::MOMENTUM:
      return {{"kp"}, {"reference_values", true}, {"rate_values", true}};
    case TaskKind::JOINT:
      return {{"kp"},
              {"kd"},
              {"reference_values", true},
              {"velocity_values", true},
              {"acceleration_values", true}};
    case TaskKind::CONSTANT:
    case TaskKind::PYTHON:
      return {};
  }
  return {};
}

int parameter_count(TaskKind kind, int dim) {
  int n = 0;
  for (const auto &p : parameter_names(kind)) n += p.per_row ? dim : p.count;
  return n;
}

// One task of the stack, in the order of wbc/formulation.py's layout (hard, soft with a varying
// matrix, soft with a constant one).
struct TaskSpec {
  TaskKind kind = TaskKind::CONSTANT;
  int dim = 0;
  double weight = 1.0;
  bool constant_matrix = false, constant = false;
  int axis = 0;                 // ZMP: 0 (x) or 1 (y)
  std::vector<int> qidx, vidx;  // POSTURE: the joints' indices in q and v
  std::vector<int> axes;        // FRAME, MOMENTUM: the rows kept (of the mode's 6 or 3);
                                // COM: the world axes of its rows (0, 1, 2), each once
  int joint = 0, mode = 0;      // FRAME: the frame's parent joint, a FrameMode
  Eigen::Matrix4d placement = Eigen::Matrix4d::Identity();  // FRAME: in the joint's frame
  std::optional<Mat> A;         // the rows' matrix where it is constant
  std::optional<Vec> b;         // and their right-hand side where the task is constant
  py::object fn = py::none();   // PYTHON: callable() -> (A, b) at the stack's current state
  // filled by the stack
  int row = 0;    // first row in the stacked rows
  int param = 0;  // first parameter in the per-tick parameter vector
};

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
  Eigen::Matrix<double, 6, Eigen::Dynamic> J6;  // a frame task's Jacobian (scratch)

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
        case TaskKind::COM: {
          if (s.dim < 1 || s.dim > 3 || int(s.axes.size()) != s.dim)
            throw std::invalid_argument("COM task: one to three axes, one per row");
          bool seen[3] = {false, false, false};
          for (const int a : s.axes) {
            if (a < 0 || a > 2 || seen[a])
              throw std::invalid_argument("COM task: an axis out of range or twice");
            seen[a] = true;
          }
          break;
        }
        case TaskKind::ZMP:
          if (s.dim != 1) throw std::invalid_argument("ZMP tasks have one row");
          if (s.axis < 0 || s.axis > 1) throw std::invalid_argument("task axis out of range");
          break;
        case TaskKind::POSTURE:
        case TaskKind::JOINT:
          if (int(s.qidx.size()) != s.dim || int(s.vidx.size()) != s.dim)
            throw std::invalid_argument("posture task: one q and v index per row");
          for (int k = 0; k < s.dim; ++k)
            if (s.qidx[k] < 0 || s.qidx[k] >= model.nq || s.vidx[k] < 0 || s.vidx[k] >= nv)
              throw std::invalid_argument("posture task: joint index out of range");
          break;
        case TaskKind::FRAME:
        case TaskKind::MOMENTUM: {
          const int width = (s.kind == TaskKind::FRAME && s.mode == FRAME_POSE) ? 6 : 3;
          if (s.kind == TaskKind::FRAME && (s.mode < 0 || s.mode > 2))
            throw std::invalid_argument("frame task: mode 0 (pose), 1 or 2 expected");
          if (s.kind == TaskKind::FRAME && (s.joint < 0 || s.joint >= int(model.njoints)))
            throw std::invalid_argument("frame task: parent joint out of range");
          if (int(s.axes.size()) != s.dim)
            throw std::invalid_argument("frame or momentum task: one axis per row");
          std::vector<bool> seen(size_t(width), false);
          for (int a : s.axes) {
            if (a < 0 || a >= width || seen[size_t(a)])
              throw std::invalid_argument("frame or momentum task: distinct axes of its mode");
            seen[size_t(a)] = true;
          }
          break;
        }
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
    J6 = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, nv);
  }

  // a frame task's rows: J q'' = a_des - drift (frame_rows' docstring in wbc/tasks/frame.py)
  void frame_rows(const Core &core, const TaskSpec &s, const double *tp) {
    const Data &d = core.data;
    Data &work = const_cast<Data &>(d);  // getFrameJacobian's workspace (iMf) only
    const auto joint = pinocchio::JointIndex(s.joint);
    const SE3 placement = se3_from(s.placement);
    const SE3 M = d.oMi[joint] * placement;
    const double kp = tp[0], kd = tp[1];
    const double *ref = tp + 2;
    const Eigen::Vector3d p_ref(ref[0], ref[1], ref[2]);
    Eigen::Matrix3d R_ref;
    R_ref << ref[3], ref[4], ref[5], ref[6], ref[7], ref[8], ref[9], ref[10], ref[11];
    const Eigen::Map<const Eigen::Matrix<double, 6, 1>> v_ref(ref + 12), a_ref(ref + 18);
    Eigen::Matrix<double, 6, 1> des, drift;
    if (s.mode == FRAME_POSE) {  // LOCAL: e = log6(M_ref^-1 M), references rotated into M
      constexpr auto LOCAL = pinocchio::LOCAL;
      pinocchio::getFrameJacobian(core.model, work, joint, placement, LOCAL, J6);
      const auto vel = pinocchio::getFrameVelocity(core.model, d, joint, placement, LOCAL);
      drift = pinocchio::getFrameAcceleration(core.model, d, joint, placement, LOCAL).toVector();
      const Eigen::Matrix<double, 6, 1> err = pinocchio::log6(SE3(R_ref, p_ref).actInv(M)).toVector();
      const Eigen::Matrix3d Rt = M.rotation().transpose();
      Eigen::Matrix<double, 6, 1> vr, ar;
      vr << Rt * v_ref.head<3>(), Rt * v_ref.tail<3>();
      ar << Rt * a_ref.head<3>(), Rt * a_ref.tail<3>();
      des = ar - kp * err - kd * (vel.toVector() - vr);
    } else {  // LOCAL_WORLD_ALIGNED, the classical acceleration of the point
      constexpr auto LWA = pinocchio::LOCAL_WORLD_ALIGNED;
      pinocchio::getFrameJacobian(core.model, work, joint, placement, LWA, J6);
      const auto vel = pinocchio::getFrameVelocity(core.model, d, joint, placement, LWA);
      drift = pinocchio::getFrameClassicalAcceleration(core.model, d, joint, placement, LWA)
                  .toVector();
      des.head<3>() = a_ref.head<3>() + kp * (p_ref - M.translation()) +
                      kd * (v_ref.head<3>() - vel.linear());
      const Eigen::Vector3d e = pinocchio::log3(Eigen::Matrix3d(M.rotation() * R_ref.transpose()));
      des.tail<3>() = a_ref.tail<3>() - kp * e + kd * (v_ref.tail<3>() - vel.angular());
    }
    const int offset = s.mode == FRAME_ORIENTATION ? 3 : 0;
    for (int k = 0; k < s.dim; ++k) {
      const int a = s.axes[size_t(k)] + offset;
      rows_A.row(s.row + k) = J6.row(a);
      rows_b[s.row + k] = des[a] - drift[a];
    }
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
        case TaskKind::COM: {  // tp: kp, kd, then per axis a (dim), p (dim), v (dim)
          const int n = s.dim;
          const double kp = tp[0], kd = tp[1];
          for (int k = 0; k < n; ++k) {
            const int i = s.axes[k];
            const double des =
                tp[2 + k] + kp * (tp[2 + n + k] - c[i]) + kd * (tp[2 + 2 * n + k] - vc[i]);
            if (!s.constant_matrix) rows_A.row(s.row + k) = d.Jcom.row(i);
            rows_b[s.row + k] = des - core.com_drift[i];
          }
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
        case TaskKind::FRAME:
          frame_rows(core, s, tp);
          break;
        case TaskKind::JOINT: {  // q''_ref + kp (q_ref - q) + kd (v_ref - v)
          const double kp = tp[0], kd = tp[1];
          const double *ref = tp + 2, *vel = ref + s.dim, *acc = vel + s.dim;
          for (int k = 0; k < s.dim; ++k)
            rows_b[s.row + k] =
                acc[k] + kp * (ref[k] - q[s.qidx[k]]) + kd * (vel[k] - v[s.vidx[k]]);
          break;
        }
        case TaskKind::MOMENTUM: {  // Ag_ang q'' = rate + kp (reference - L) - dAg_ang v
          const double kp = tp[0];
          const auto L = d.hg.angular();
          for (int k = 0; k < s.dim; ++k) {
            const int a = s.axes[size_t(k)];
            rows_A.row(s.row + k) = d.Ag.row(3 + a);
            rows_b[s.row + k] = tp[1 + s.dim + k] + kp * (tp[1 + k] - L[a]) - drift[3 + a];
          }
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

}  // namespace
