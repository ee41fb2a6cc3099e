#pragma once
// Declarations of the per-area binding functions called from module.cpp, and small helpers
// shared by them (numpy <-> std::vector without copies where possible).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <vector>

namespace brdfmix {
namespace python {

namespace py = pybind11;

void bind_grid(py::module_& m);
void bind_clustering(py::module_& m);

/// A numpy array that owns `data` (moved in, no copy) with the given shape (C order).
template <typename T>
py::array_t<T> to_numpy(std::vector<T>&& data, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(data));
  py::capsule free_when_done(owned, [](void* p) { delete reinterpret_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owned->data(), free_when_done);
}

}  // namespace python
}  // namespace brdfmix
