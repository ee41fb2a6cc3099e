// brdfmix._native: thin pybind11 bindings over the C++ core. No algorithms live here: type
// conversion (row-major numpy <-> Eigen / std::vector), GIL release on long calls, and the
// mapping of brdfmix's typed C++ errors to Python exceptions.
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "brdfmix/base/error.h"

namespace py = pybind11;

PYBIND11_MODULE(_native, m) {
  m.doc() = "brdfmix native core (C++17): databases, image slices, pipeline numerics";
  m.attr("__version__") = BRDFMIX_VERSION;  // CMake: the project version (bl_info in __init__.py)

  // Python exception types; brdfmix/core/errors.py re-exports them.
  static py::exception<brdfmix::Error> base(m, "BrdfmixError", PyExc_Exception);
  static py::exception<brdfmix::FormatError> format_error(m, "FormatError", base.ptr());
  static py::exception<brdfmix::IoError> io_error(m, "BrdfmixIOError", base.ptr());
  static py::exception<brdfmix::InvalidArgument> invalid(m, "InvalidArgument", base.ptr());
  static py::exception<brdfmix::GeometryError> geometry(m, "GeometryError", base.ptr());
  static py::exception<brdfmix::Cancelled> cancelled(m, "Cancelled", base.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const brdfmix::FormatError& e) {
      PyErr_SetString(format_error.ptr(), e.what());
    } catch (const brdfmix::IoError& e) {
      PyErr_SetString(io_error.ptr(), e.what());
    } catch (const brdfmix::InvalidArgument& e) {
      PyErr_SetString(invalid.ptr(), e.what());
    } catch (const brdfmix::GeometryError& e) {
      PyErr_SetString(geometry.ptr(), e.what());
    } catch (const brdfmix::Cancelled& e) {
      PyErr_SetString(cancelled.ptr(), e.what());
    } catch (const brdfmix::Error& e) {
      PyErr_SetString(base.ptr(), e.what());
    }
  });

  // One call per area; each lives in its own bind_<area>.cpp.
  brdfmix::python::bind_grid(m);
  brdfmix::python::bind_database(m);
  brdfmix::python::bind_image(m);
  brdfmix::python::bind_blend(m);
  brdfmix::python::bind_render(m);
  brdfmix::python::bind_fit(m);
  brdfmix::python::bind_reduction(m);
  brdfmix::python::bind_delaunay(m);
  brdfmix::python::bind_nbrdf(m);
  brdfmix::python::bind_clustering(m);
}
