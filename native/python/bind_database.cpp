// Databases, materials, MERL files and image slices.
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include <cstring>

#include "bindings.h"
#include "brdfmix/base/error.h"
#include "brdfmix/brdf/tabular_brdf.h"
#include "brdfmix/io/database.h"
#include "brdfmix/io/merl_io.h"

namespace brdfmix {
namespace python {
namespace {

SliceSpec slice_spec(int resolution) {
  if (resolution < 0)
    throw InvalidArgument("slice resolution must be 0 (native) or N >= 2, got " + std::to_string(resolution));
  SliceSpec s;
  s.resolution = resolution;
  return s;
}

}  // namespace

void check_table_arrays(const TableValues& values, const TableMask& valid, const std::string& what) {
  if (values.ndim() != 4 || values.shape(0) != 3 || values.shape(1) != merl::kThetaH ||
      values.shape(2) != merl::kThetaD || values.shape(3) != merl::kPhiD)
    throw InvalidArgument(what + " values have shape " + shape_of(values) +
                          "; expected (3, 90, 90, 180) (channel, theta_h, theta_d, phi_d)");
  if (valid.ndim() != 3 || valid.shape(0) != merl::kThetaH || valid.shape(1) != merl::kThetaD ||
      valid.shape(2) != merl::kPhiD)
    throw InvalidArgument(what + " mask has shape " + shape_of(valid) + "; expected (90, 90, 180)");
}

TabularBrdf table_from_numpy(const TableValues& values, const TableMask& valid, const std::string& what) {
  check_table_arrays(values, valid, what);
  TabularBrdf t;
  std::memcpy(t.values.data(), values.data(), merl::kValues * sizeof(float));
  const uint8_t* v = valid.data();
  for (std::size_t i = 0; i < merl::kSamples; ++i) t.valid[i] = v[i] ? 1 : 0;
  return t;
}

py::tuple table_to_numpy(TabularBrdf&& t) {
  auto values = to_numpy(std::move(t.values), {3, merl::kThetaH, merl::kThetaD, merl::kPhiD});
  auto valid = to_numpy(std::move(t.valid), {merl::kThetaH, merl::kThetaD, merl::kPhiD});
  return py::make_tuple(values, valid);
}

void bind_database(py::module_& m) {
  // pybind11 holders cannot be shared_ptr<const T>; materials are immutable through this API anyway.
  py::class_<Material, std::shared_ptr<Material>>(m, "Material",
                                                  "One measured material (MERL file, NBRDF network or built-in model).")
      .def_property_readonly("name", [](const Material& mat) { return fs_str(mat.name()); })
      .def_property_readonly("source", [](const Material& mat) { return fs_str(mat.source()); })
      .def_property_readonly("kind", &Material::kind)
      .def_property_readonly("category", &Material::category)
      .def(
          "table",
          [](const Material& mat) {
            TabularBrdf t;
            {
              py::gil_scoped_release release;
              t = mat.table();
            }
            return table_to_numpy(std::move(t));
          },
          "(values (3, 90, 90, 180) float32 in 1/sr, valid (90, 90, 180) uint8) on the MERL grid")
      .def(
          "slice",
          [](const Material& mat, int resolution) {
            ImageSlice s;
            {
              py::gil_scoped_release release;
              s = make_image_slice(mat.slice_plane(), slice_spec(resolution));
            }
            const int rows = s.rows, cols = s.cols;
            return py::make_tuple(to_numpy(std::move(s.rgb), {rows, cols, 3}),
                                  to_numpy(std::move(s.valid), {rows, cols}));
          },
          py::arg("resolution") = 0,
          "(rgb (rows, cols, 3) float32, valid (rows, cols) uint8): phi_d = 90 deg, rows theta_d, cols theta_h");

  py::class_<Database>(m, "Database", "A named, ordered set of materials from one source.")
      .def_static(
          "open",
          [](const py::object& path) {
            const std::string p = fs_path(path);
            py::gil_scoped_release release;
            return Database::open(p);
          },
          py::arg("path"), "Open 'builtin', a folder of MERL .binary files, a folder of NBRDF networks, or one file.")
      .def_property_readonly("kind", &Database::kind)
      .def_property_readonly("path", [](const Database& db) { return fs_str(db.path()); })
      .def_property_readonly("names",
                             [](const Database& db) {
                               py::list out;
                               for (const auto& n : db.names()) out.append(fs_str(n));
                               return out;
                             })
      .def_property_readonly("stamps",
                             [](const Database& db) {
                               py::list out;
                               for (const auto& s : db.stamps())
                                 out.append(py::make_tuple(fs_str(s.path), s.size, s.mtime_ns));
                               return out;
                             })
      .def("__len__", &Database::size)
      .def(
          "material",
          [](const Database& db, const py::object& name) {
            return std::const_pointer_cast<Material>(db.material(fs_path(name)));
          },
          py::arg("name"))
      .def(
          "material_at",
          [](const Database& db, std::size_t i) { return std::const_pointer_cast<Material>(db.material(i)); },
          py::arg("index"))
      .def(
          "index_of", [](const Database& db, const py::object& name) { return db.index_of(fs_path(name)); },
          py::arg("name"))
      .def(
          "slice_base",
          [](const Database& db, int resolution, const py::object& progress) {
            const SliceSpec spec = slice_spec(resolution);
            std::vector<float> x(db.size() * spec.features());
            std::vector<uint8_t> valid(db.size() * std::size_t(spec.rows()) * spec.cols());
            const ProgressCallback cb = progress_from_python(progress);
            {
              py::gil_scoped_release release;
              db.slice_base(spec, x.data(), valid.data(), cb);
            }
            const auto n = py::ssize_t(db.size());
            return py::make_tuple(to_numpy(std::move(x), {n, py::ssize_t(spec.features())}),
                                  to_numpy(std::move(valid), {n, py::ssize_t(spec.rows()) * spec.cols()}));
          },
          py::arg("resolution") = 0, py::arg("progress") = py::none(),
          "(X (N, rows*cols*3) float32, valid (N, rows*cols) uint8): one image slice per row, HWC");

  m.def("closest_name", &closest_name, py::arg("wanted"), py::arg("names"));
  m.def(
      "lookup_table",
      [](const TableValues& values, const TableMask& valid,
         const py::array_t<double, py::array::c_style | py::array::forcecast>& wi,
         const py::array_t<double, py::array::c_style | py::array::forcecast>& wo, bool trilinear) {
        const TabularBrdf t = table_from_numpy(values, valid);
        if (wi.ndim() != 2 || wi.shape(1) != 3 || wo.ndim() != 2 || wo.shape(1) != 3 || wi.shape(0) != wo.shape(0))
          throw InvalidArgument("wi and wo must both have shape (n, 3)");
        const std::size_t n = std::size_t(wi.shape(0));
        std::vector<float> rgb(n * 3, 0.0f);
        std::vector<uint8_t> ok(n, 0);
        const auto mode = trilinear ? TabularBrdf::Lookup::Trilinear : TabularBrdf::Lookup::MerlBin;
        for (std::size_t i = 0; i < n; ++i)
          ok[i] = t.lookup(wi.data() + 3 * i, wo.data() + 3 * i, mode, rgb.data() + 3 * i);
        return py::make_tuple(to_numpy(std::move(rgb), {py::ssize_t(n), 3}), to_numpy(std::move(ok), {py::ssize_t(n)}));
      },
      py::arg("values"), py::arg("valid"), py::arg("wi"), py::arg("wo"), py::arg("trilinear") = false,
      "BRDF values of a table at direction pairs: MERL's own bin lookup, or trilinear. -> (rgb (n, 3), ok (n,))");
  m.def(
      "read_merl", [](const py::object& path) { return table_to_numpy(read_merl(fs_path(path))); }, py::arg("path"),
      "(values, valid) of a MERL .binary file.");
  m.def(
      "write_merl",
      [](const py::object& path, const TableValues& values, const TableMask& valid) {
        check_table_arrays(values, valid, "table");
        const std::string p = fs_path(path);
        py::gil_scoped_release release;  // the arrays stay referenced (alive) by the arguments
        write_merl(p, values.data(), valid.data());
      },
      py::arg("path"), py::arg("values"), py::arg("valid"), "Write a table as a MERL .binary (atomically).");
  m.def(
      "export_merl",
      [](const Material& mat, const py::object& path) {
        const std::string p = fs_path(path);
        py::gil_scoped_release release;
        export_merl(mat, p);
      },
      py::arg("material"), py::arg("path"),
      "Write a material as a MERL .binary (MERL sources are copied bit-exactly).");
  m.def(
      "merl_file_check", [](const py::object& path) { MerlFile f(fs_path(path)); }, py::arg("path"),
      "Raise FormatError/BrdfmixIOError unless path is a well-formed MERL .binary file.");
}

}  // namespace python
}  // namespace brdfmix
