#pragma once
// Declarations of the per-area binding functions called from module.cpp, and small helpers
// shared by them (numpy <-> std::vector without copies where possible).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "brdfmix/base/progress.h"

namespace brdfmix {
struct SphereRenderOptions;
struct TabularBrdf;
namespace python {

namespace py = pybind11;

void bind_grid(py::module_& m);
void bind_database(py::module_& m);
void bind_image(py::module_& m);
void bind_blend(py::module_& m);
void bind_render(py::module_& m);
void bind_fit(py::module_& m);
void bind_reduction(py::module_& m);
void bind_delaunay(py::module_& m);
void bind_nbrdf(py::module_& m);
void bind_clustering(py::module_& m);

/// A numpy array that owns `data` (moved in, no copy) with the given shape (C order).
template <typename T>
py::array_t<T> to_numpy(std::vector<T>&& data, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(data));
  py::capsule free_when_done(owned, [](void* p) { delete reinterpret_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owned->data(), free_when_done);
}

/// An array's shape as Python prints it, for error messages: "(3, 90)", "(5,)".
inline std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

/// A MERL table as numpy arrays: float32 / uint8 C-contiguous arrays are used in place, anything
/// else is converted once.
using TableValues = py::array_t<float, py::array::c_style | py::array::forcecast>;
using TableMask = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>;

/// The one check of a table's arrays: values (3, 90, 90, 180) and valid (90, 90, 180), else
/// InvalidArgument naming `what` (the argument, e.g. "table_values") and the shape it got.
void check_table_arrays(const TableValues& values, const TableMask& valid, const std::string& what);

/// The one numpy -> table converter: a copy of (values, valid), checked by check_table_arrays,
/// valid normalised to 0 / 1.
TabularBrdf table_from_numpy(const TableValues& values, const TableMask& valid, const std::string& what = "table");

/// A table as (values (3, 90, 90, 180) float32, valid (90, 90, 180) uint8), moved, not copied.
py::tuple table_to_numpy(TabularBrdf&& table);

/// Lights of the sphere renderers: [(direction towards the light, irradiance RGB)].
using LightList = std::vector<std::pair<std::array<double, 3>, std::array<double, 3>>>;

/// The arguments both sphere renderers take, as their options; environment: None, a radiance
/// (float or RGB triple), "sky" or "dome". `caller` names the Python function in error messages.
SphereRenderOptions render_options(int width, int height, const LightList& lights, const py::object& environment,
                                   int env_samples, int env_albedo_nodes, double margin, int supersampling,
                                   const char* caller);

/// A file-system string (path or file-derived name) as Python str, decoded like os.fsdecode:
/// bytes that are not UTF-8 survive as surrogate escapes instead of raising.
inline py::str fs_str(const std::string& s) {
  PyObject* o = PyUnicode_DecodeFSDefaultAndSize(s.data(), py::ssize_t(s.size()));
  if (!o) throw py::error_already_set();
  return py::reinterpret_steal<py::str>(o);
}

/// Python path-like -> the bytes the OS uses (os.fsencode), so non-UTF-8 paths reach the core intact.
inline std::string fs_path(const py::object& path) {
  const py::object encoded = py::module_::import("os").attr("fsencode")(path);
  return encoded.cast<std::string>();
}

/// A core progress callback over a Python callable progress(fraction, status) -> bool | None
/// (None counts as "go on"); called from worker threads, so it takes the GIL. None => no callback.
inline ProgressCallback progress_from_python(const py::object& progress) {
  if (progress.is_none()) return {};
  // Copies may be destroyed on worker threads: release the Python object under the GIL.
  std::shared_ptr<py::object> fn(new py::object(progress), [](py::object* o) {
    py::gil_scoped_acquire gil;
    delete o;
  });
  return [fn](double fraction, const std::string& status) {
    py::gil_scoped_acquire gil;
    const py::object r = (*fn)(fraction, status);
    return r.is_none() || r.cast<bool>();
  };
}

}  // namespace python
}  // namespace brdfmix
