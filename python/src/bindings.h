// Shared helpers of the juggler Python module's translation units (docs/python.md).
#pragma once
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstddef>
#include <stdexcept>
#include <string>

#include <juggler/core/types.h>

#include <juggler/core/status.h>

namespace juggler::python {
namespace py = pybind11;

/// The Python name of a C++ enumerator: without the k prefix, in snake case
/// ("kOutOfEnvelope" -> "out_of_envelope").
inline std::string python_enum_name(const char* id) {
  std::string out;
  const char* c = id;
  if (c[0] == 'k' && c[1] >= 'A' && c[1] <= 'Z') ++c;
  for (; *c; ++c) {
    if (*c >= 'A' && *c <= 'Z') {
      if (!out.empty()) out += '_';
      out += static_cast<char>(*c - 'A' + 'a');
    } else {
      out += *c;
    }
  }
  return out;
}

/// A status enum of include/juggler/core/status.h as a Python enum, from the enum's
/// StatusName table (values, C++ names, texts): the Python names are the C++ ones
/// without the k prefix, in snake case (python_enum_name). Adds `description` (the
/// table's text, as to_string), `usable`, `is_ok`, `is_degraded` and `is_failure` (KDL
/// sign convention: 0 ok, > 0 degraded but usable, < 0 failure). Not `ok`: a property of
/// that name would hide the enum value `ok`.
template <typename E, std::size_t N>
py::enum_<E> status_enum(py::module_& m, const char* name, const char* doc, const StatusName<E> (&table)[N]) {
  py::enum_<E> e(m, name, doc);
  for (std::size_t i = 0; i < N; ++i) e.value(python_enum_name(table[i].id).c_str(), table[i].value, table[i].text);
  e.def_property_readonly(
      "description", [&table](E s) { return std::string(status_name(table, s)); },
      "The C++ status text (to_string).");
  e.def_property_readonly("usable", [](E s) { return juggler::usable(s); }, "ok or degraded (value >= 0).");
  e.def_property_readonly("is_ok", [](E s) { return juggler::is_ok(s); }, "value == 0.");
  e.def_property_readonly("is_degraded", [](E s) { return juggler::is_degraded(s); }, "value > 0: usable, degraded.");
  e.def_property_readonly("is_failure", [](E s) { return juggler::is_failure(s); }, "value < 0: not to be used.");
  return e;
}

/// A 3-vector argument given as anything NumPy reads (the fallback overload of a binding
/// whose typed overload refused it): TypeError "<what>: expected 3 numbers (<unit>), got
/// <type>" for a value that is not numbers, ValueError "<what>: expected 3 numbers (<unit>),
/// got shape (2,)" for the wrong shape. Short messages, not pybind11's overload listing.
inline Vec3 vec3_argument(const py::handle& h, const std::string& what, const char* unit) {
  py::array_t<double, py::array::c_style | py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  } catch (const py::error_already_set&) {
  }
  PyErr_Clear();
  if (!a || py::isinstance<py::str>(h))
    throw py::type_error(what + ": expected 3 numbers (" + unit + "), got " +
                         std::string(py::str(py::type::handle_of(h).attr("__name__"))));
  if (a.ndim() != 1 || a.shape(0) != 3) {
    std::string shape = "(";
    for (py::ssize_t i = 0; i < a.ndim(); ++i) shape += std::to_string(a.shape(i)) + (a.ndim() == 1 ? ",": i + 1 < a.ndim() ? ", " : "");
    throw py::value_error(what + ": expected 3 numbers (" + unit + "), got shape " + shape + ")");
  }
  return Vec3(a.data()[0], a.data()[1], a.data()[2]);
}

void bind_sim(py::module_& m);
void bind_robot(py::module_& m);
void bind_nls(py::module_& m);
void bind_planning(py::module_& m);
void bind_sweep(py::module_& m);

}  // namespace juggler::python
