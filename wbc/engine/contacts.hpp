// The contacts of the contact stack (wbc/contacts.py): ContactSpec, the rows of a frame's 6-D
// Jacobian a contact's force acts through and holds, its per-tick parameters, and the counts
// the stack is laid out by (contact_stack.hpp).
#pragma once

#include "common.hpp"

#include <algorithm>
#include <string>
#include <vector>

namespace {

// A contact (wbc.PointContact, wbc.SurfaceContact) at a frame: its parent joint and its
// placement in that joint's frame (the model description has no frames), the rows of the
// frame's 6-D LOCAL_WORLD_ALIGNED Jacobian (0-2 linear x, y, z; 3-5 angular) its force
// variables act through, and the rows its acceleration holds. The planar toe: force (0, 2) or
// (0, 2, 4) with the moment, motion (0, 2); a 3-D point: (0, 1, 2) both; a sole: all six. Its
// gains and reference are per-tick parameters (contact_parameter_names): the reference has one
// coordinate per linear motion row. With local, the rows are the LOCAL Jacobian's (the force is
// the wrench in the frame's axes, the held acceleration its spatial one), the position error
// R^T (p - p_ref) in those axes.
struct ContactSpec {
  int joint = 0;
  Eigen::Matrix4d placement = Eigen::Matrix4d::Identity();
  std::vector<int> force_rows, motion_rows;
  bool local = false;  // the rows of the LOCAL Jacobian instead (a sole: its wrench, its axes)

  int linear_rows() const {
    return int(std::count_if(motion_rows.begin(), motion_rows.end(), [](int r) { return r < 3; }));
  }
  int parameter_count() const { return 3 + linear_rows(); }
};

// the per-tick parameters of a contact, in the order the stack reads them (has_reference 0:
// the reference is where the contact is now, as ContactState sets it at its first update);
// "reference" stands for one value per linear motion row
std::vector<std::string> contact_parameter_names() {
  return {"kp", "kd", "has_reference", "reference"};
}

void check_rows(const std::vector<int> &rows, const char *what) {
  std::vector<bool> seen(6, false);
  for (int r : rows) {
    if (r < 0 || r > 5 || seen[size_t(r)])
      throw std::invalid_argument(std::string("contact ") + what + ": distinct rows in 0..5");
    seen[size_t(r)] = true;
  }
}

int force_dim(const std::vector<ContactSpec> &contacts) {
  int n = 0;
  for (const auto &c : contacts) n += int(c.force_rows.size());
  return n;
}

int motion_dim(const std::vector<ContactSpec> &contacts) {
  int n = 0;
  for (const auto &c : contacts) n += int(c.motion_rows.size());
  return n;
}

int contact_parameters(const std::vector<ContactSpec> &contacts) {
  int n = 0;
  for (const auto &c : contacts) n += c.parameter_count();
  return n;
}

}  // namespace
