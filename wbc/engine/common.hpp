// What every file of the compiled engine (wbc/engine/, the extension wbc._core) shares: the
// names of pybind11 and ProxSuite, the Eigen types, BadState (wbc.InvalidInput on the Python
// face, wbc/_compiled.py) and to_array (a vector as a new numpy array).
//
// The engine is one translation unit: bindings.cpp includes every header here, once. Each
// header keeps its code in the unnamed namespace, as the single file did (internal linkage:
// its free functions need no `inline`); so never include these headers from a second .cpp.
#pragma once

#include <proxsuite/proxqp/dense/dense.hpp>

#include <Eigen/Core>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <stdexcept>

namespace {

namespace py = pybind11;
namespace pqp = proxsuite::proxqp;

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using QPMat = pqp::dense::Mat<double>;
using CRef = Eigen::Ref<const Vec>;

// Raised on a wrong shape or a non-finite entry; Python turns it into wbc.InvalidInput.
struct BadState : std::invalid_argument {
  using std::invalid_argument::invalid_argument;
};

py::array_t<double> to_array(const Vec &v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

}  // namespace
