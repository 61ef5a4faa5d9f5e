// What a solve reads from Python: q and v (vector_of), and the per-tick parameters, read
// straight from the tasks' and contacts' objects (ParameterSource, ParameterReader: the fast
// path of wbc/backends/compiled.py's gather) or from a list of numbers (read_params).
#pragma once

#include "common.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace {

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
  py::object array;  // attribute name of a float64 array of array_dim values (no flag), or None
  int array_dim = 0;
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
                       (s.point.is_none() ? 0 : 1 + s.point_dim) +
                       (s.array.is_none() ? 0 : s.array_dim);
      if (fast != s.count || s.point_dim < 0 || s.array_dim < 0)
        throw std::invalid_argument("parameter source: count != fields + keys + point + array");
      for (auto &f : s.fields) f = intern(f);
      if (!s.mapping.is_none()) s.mapping = intern(s.mapping);
      if (!s.point.is_none()) s.point = intern(s.point);
      if (!s.array.is_none()) s.array = intern(s.array);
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
    if (!s.array.is_none()) {
      PyObject *p = PyObject_GetAttr(o, s.array.ptr());
      if (!p) {
        PyErr_Clear();
        return false;
      }
      auto values = py::reinterpret_steal<py::object>(p);
      using Exact = py::array_t<double, py::array::c_style>;
      if (!Exact::check_(values)) return false;
      const auto a = py::reinterpret_borrow<Exact>(values);
      if (a.ndim() != 1 || a.shape(0) != s.array_dim) return false;
      for (int i = 0; i < s.array_dim; ++i)
        if (!std::isfinite(out[k++] = a.data()[i])) return false;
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

}  // namespace
