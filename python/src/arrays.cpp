#include "arrays.h"

#include <cmath>
#include <limits>

#include "core/error.h"

namespace edac::python {

std::string shape_text(const std::vector<py::ssize_t>& shape) {
  std::string text = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) text += ", ";
    text += shape[i] < 0 ? "N" : std::to_string(shape[i]);
  }
  if (shape.size() == 1) text += ",";
  return text + ")";
}

namespace {

bool shape_matches(const std::vector<py::ssize_t>& got, const std::vector<py::ssize_t>& want) {
  if (want.empty() || got.size() != want.size()) return false;
  for (std::size_t i = 0; i < got.size(); ++i)
    if (want[i] >= 0 && got[i] != want[i]) return false;
  return true;
}

std::string expected_text(const std::vector<py::ssize_t>& expected, const std::vector<py::ssize_t>& alt) {
  std::string text = shape_text(expected);
  if (!alt.empty()) text += " or " + shape_text(alt);
  return text;
}

// "[3]" or "[2, 5]": the index of flat position i in `shape`.
std::string index_text(py::ssize_t i, const std::vector<py::ssize_t>& shape) {
  std::vector<py::ssize_t> index(shape.size());
  for (std::size_t d = shape.size(); d-- > 0;) {
    index[d] = shape[d] > 0 ? i % shape[d] : 0;
    i = shape[d] > 0 ? i / shape[d] : 0;
  }
  std::string text = "[";
  for (std::size_t d = 0; d < index.size(); ++d) {
    if (d > 0) text += ", ";
    text += std::to_string(index[d]);
  }
  return text + "]";
}

template <class T>
CheckedArray<T> checked_input(py::handle input, const std::string& name, const std::vector<py::ssize_t>& expected,
                              bool finite, const std::vector<py::ssize_t>& alt) {
  const std::string wanted = "a float32 or float64 array of shape " + expected_text(expected, alt);
  py::array array;
  if (py::isinstance<py::array>(input)) {
    array = py::reinterpret_borrow<py::array>(input);
  } else if (py::isinstance<py::list>(input) || py::isinstance<py::tuple>(input)) {
    try {
      array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(input);
    } catch (const py::error_already_set&) {
    }
    if (!array) {
      PyErr_Clear();
      throw py::type_error(name + " must be " + wanted + "; this list does not convert to float64 numbers");
    }
  } else {
    throw py::type_error(name + " must be " + wanted + ", not " +
                         std::string(py::str(py::type::handle_of(input).attr("__name__"))));
  }
  const bool is_double = py::isinstance<py::array_t<double>>(array);
  const bool is_float = !is_double && py::isinstance<py::array_t<float>>(array);
  if (!is_double && !is_float)
    throw py::type_error(name + " has dtype " + std::string(py::str(array.dtype())) + "; expected " + wanted +
                         " (edac does not cast other dtypes)");
  CheckedArray<T> out;
  out.shape.assign(array.shape(), array.shape() + array.ndim());
  if (!shape_matches(out.shape, expected) && !shape_matches(out.shape, alt))
    throw Error(name + " has shape " + shape_text(out.shape) + "; expected " + expected_text(expected, alt));
  if (!(array.flags() & py::array::c_style))
    throw Error(name + " is not C-contiguous (a slice or transpose?); pass np.ascontiguousarray(" + name +
                "), shape " + expected_text(expected, alt));
  const py::ssize_t n = out.size();
  auto check = [&](py::ssize_t i, double v) {
    if (finite && !std::isfinite(v)) throw Error(name + index_text(i, out.shape) + " is not finite (" + std::to_string(v) + ")");
  };
  constexpr bool want_double = std::is_same_v<T, double>;
  if (want_double == is_double) {
    out.data = static_cast<const T*>(array.data());
    out.keep_alive = array;
    if (finite)
      for (py::ssize_t i = 0; i < n; ++i) check(i, out.data[i]);
  } else {
    out.converted.resize(static_cast<std::size_t>(n));
    if (is_float) {
      const float* from = static_cast<const float*>(array.data());
      for (py::ssize_t i = 0; i < n; ++i) {
        check(i, from[i]);
        out.converted[i] = static_cast<T>(from[i]);
      }
    } else {
      const double* from = static_cast<const double*>(array.data());
      for (py::ssize_t i = 0; i < n; ++i) {
        check(i, from[i]);
        if (finite && std::abs(from[i]) > std::numeric_limits<float>::max())
          throw Error(name + index_text(i, out.shape) + " (" + std::to_string(from[i]) + ") is outside float32's range");
        out.converted[i] = static_cast<T>(from[i]);
      }
    }
    out.data = out.converted.data();
  }
  return out;
}

}  // namespace

CheckedArray<double> double_input(py::handle input, const std::string& name, const std::vector<py::ssize_t>& expected,
                                  bool finite, const std::vector<py::ssize_t>& alt) {
  return checked_input<double>(input, name, expected, finite, alt);
}

CheckedArray<float> float_input(py::handle input, const std::string& name, const std::vector<py::ssize_t>& expected,
                                bool finite, const std::vector<py::ssize_t>& alt) {
  return checked_input<float>(input, name, expected, finite, alt);
}

py::array_t<double> copy_array(const std::vector<double>& values) {
  py::array_t<double> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}

}  // namespace edac::python
