// The rows a user's Python callable gives at each tick, checked and converted: a
// TaskKind.PYTHON task's (A, b), a LimitSpec.fn limit's (C, l, u) (wbc.Task and wbc.Limit
// subclasses; wbc/backends/compiled.py hands the callables over).
#pragma once

#include "common.hpp"

#include <string>

namespace {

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

}  // namespace
