// NumPy arrays in and out of the engine. Inputs are checked before any engine code sees them:
// float32 or float64 only (a float32 input widens exactly; no other dtype is cast), the
// expected shape, C-contiguous, native byte order and finite where the engine needs numbers.
// Each refusal names the input, what it got and the expected shape. Python lists and tuples
// of numbers are read as float64 arrays.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string>
#include <vector>

namespace edac::python {

namespace py = pybind11;

// An input's float values in the type the engine takes: a view of the array when it already
// has that type, else a converted copy held here.
template <class T>
struct CheckedArray {
  const T* data = nullptr;
  std::vector<py::ssize_t> shape;
  std::vector<T> converted;
  py::object keep_alive;  // the array `data` points into
  py::ssize_t size() const {
    py::ssize_t n = 1;
    for (auto d : shape) n *= d;
    return n;
  }
  py::ssize_t rows() const { return shape.empty() ? 1 : shape[0]; }
};

// `expected`: the shape wanted, -1 for a free dimension. `alt`, when not empty, is a second
// accepted shape (a single observation or a batch). `finite`: refuse NaN and ±inf.
CheckedArray<double> double_input(py::handle input, const std::string& name, const std::vector<py::ssize_t>& expected,
                                  bool finite, const std::vector<py::ssize_t>& alt = {});
CheckedArray<float> float_input(py::handle input, const std::string& name, const std::vector<py::ssize_t>& expected,
                                bool finite, const std::vector<py::ssize_t>& alt = {});

// "(3,)", "(N, 11)": a shape as NumPy prints it, -1 as N.
std::string shape_text(const std::vector<py::ssize_t>& shape);

// A new array holding a copy of `values`.
py::array_t<double> copy_array(const std::vector<double>& values);

// An array over `values` without copying them: the vector moves into the array's owner.
template <class T>
py::array owned_array(std::vector<T>&& values, std::vector<py::ssize_t> shape, py::dtype dtype = py::dtype::of<T>()) {
  auto* owner = new std::vector<T>(std::move(values));
  py::capsule free_owner(owner, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array(dtype, std::move(shape), owner->data(), free_owner);
}

}  // namespace edac::python
