// The reference sphere renderer, tone mapping and colour difference.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "bindings.h"
#include "brdfmix/base/error.h"
#include "brdfmix/brdf/tabular_evaluator.h"
#include "brdfmix/render/color_difference.h"
#include "brdfmix/render/sphere_renderer.h"
#include "brdfmix/render/tone_map.h"

namespace brdfmix {
namespace python {
namespace {

using Vec3 = std::array<double, 3>;
using F32Array = py::array_t<float, py::array::c_style | py::array::forcecast>;
using U8Array = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>;

void set_render_environment(const py::object& environment, SphereRenderOptions& o, const char* caller) {
  if (environment.is_none()) return;
  if (py::isinstance<py::str>(environment)) {
    const std::string name = environment.cast<std::string>();
    if (name != "sky" && name != "dome")
      throw InvalidArgument(std::string(caller) + ": unknown environment '" + name +
                            "'; use None, a radiance (float or RGB triple), \"sky\" or \"dome\"");
    o.environment = name == "sky" ? EnvironmentKind::Sky : EnvironmentKind::SkyDome;
    return;
  }
  o.environment = EnvironmentKind::Constant;
  if (py::isinstance<py::float_>(environment) || py::isinstance<py::int_>(environment)) {
    const double l = environment.cast<double>();
    o.environment_radiance = {l, l, l};
    return;
  }
  try {
    o.environment_radiance = environment.cast<Vec3>();
  } catch (const py::cast_error&) {
    throw InvalidArgument(std::string(caller) +
                          ": environment must be None, a radiance (float or RGB triple), \"sky\" or \"dome\"");
  }
}

}  // namespace

SphereRenderOptions render_options(int width, int height, const LightList& lights, const py::object& environment,
                                   int env_samples, int env_albedo_nodes, double margin, int supersampling,
                                   const char* caller) {
  SphereRenderOptions o;
  o.width = width;
  o.height = height;
  o.margin = margin;
  o.supersampling = supersampling;
  o.env_samples = env_samples;
  o.env_albedo_nodes = env_albedo_nodes;
  for (const auto& l : lights) o.lights.push_back({l.first, l.second});
  set_render_environment(environment, o, caller);
  return o;
}

void bind_render(py::module_& m) {
  m.def(
      "render_sphere",
      [](const F32Array& table_values, const U8Array& valid, int width, int height, const LightList& lights,
         const py::object& environment, int env_samples, int env_albedo_nodes, double margin, int supersampling,
         bool return_info) -> py::object {
        const SphereRenderOptions o = render_options(width, height, lights, environment, env_samples, env_albedo_nodes,
                                                     margin, supersampling, "render_sphere");
        auto table = std::make_shared<TabularBrdf>(table_from_numpy(table_values, valid, "render_sphere's table"));
        SphereRender r;
        {
          py::gil_scoped_release release;
          const TabularEvaluator brdf(std::move(table));
          r = render_sphere(brdf, o);
        }
        py::array_t<float> image = to_numpy(std::move(r.image.pixels), {height, width, 4});
        if (!return_info) return std::move(image);
        py::dict info;
        info["mask"] = to_numpy(std::move(r.mask), {height, width});
        info["invalid_evaluations"] = r.invalid_evaluations;
        info["evaluations"] = r.evaluations;
        info["pixel_size"] = r.pixel_size;
        info["env_samples_used"] = r.env_samples_used;
        return py::make_tuple(image, info);
      },
      py::arg("table_values"), py::arg("valid"), py::arg("width") = 256, py::arg("height") = 256,
      py::arg("lights") = LightList{}, py::arg("environment") = py::none(), py::arg("env_samples") = 1024,
      py::arg("env_albedo_nodes") = 0, py::arg("margin") = 0.02, py::arg("supersampling") = 1,
      py::arg("return_info") = false,
      "Renders the unit sphere (orthographic camera along -z, world y up) with a tabular BRDF\n"
      "(trilinear lookup). lights: [(direction_to_light(3), irradiance_rgb(3)), ...];\n"
      "environment: None, a constant radiance (float or RGB) integrated with env_samples nodes,\n"
      "\"sky\" (the light set of sky_lights()) or \"dome\" (the smooth world sky_dome_radiance(),\n"
      "integrated with env_samples nodes at every point). env_albedo_nodes=K > 0 integrates the constant\n"
      "environment at K theta_o nodes and interpolates (valid for isotropic BRDFs; tables are). Returns (height, "
      "width, 4) float32 linear RGBA\n"
      "(alpha = coverage); with return_info=True also a dict (mask, invalid_evaluations,\n"
      "evaluations, pixel_size, env_samples_used).");

  m.def(
      "sky_lights",
      [] {
        LightList out;
        for (const auto& l : sky_lights()) out.emplace_back(l.direction, l.irradiance);
        return out;
      },
      "The procedural sky as directional lights [(direction_to_light, irradiance_rgb), ...] in the\n"
      "renderer's world frame (x right, y up, z towards the camera); the last one is the sun.");

  m.def(
      "sky_dome",
      [] {
        const SkyDome& d = sky_dome();
        py::dict out;
        out["horizon"] = d.horizon;
        out["zenith"] = d.zenith;
        out["ground_fade_rate"] = d.ground_fade_rate;
        out["glow_direction"] = d.glow_direction;
        out["glow_radiance"] = d.glow_radiance;
        out["glow_exponent"] = d.glow_exponent;
        return out;
      },
      "The parameters of the smooth sky world (environment=\"dome\"): horizon, zenith, ground_fade_rate,\n"
      "glow_direction, glow_radiance, glow_exponent; see sky_dome_radiance for the formula.");

  m.def(
      "sky_dome_radiance",
      [](const py::array_t<double, py::array::c_style | py::array::forcecast>& directions) {
        if (directions.ndim() != 2 || directions.shape(1) != 3)
          throw InvalidArgument("sky_dome_radiance: directions has shape " + shape_of(directions) +
                                "; expected (n, 3) world directions");
        const py::ssize_t n = directions.shape(0);
        std::vector<double> out(std::size_t(n) * 3);
        const double* d = directions.data();
        for (py::ssize_t i = 0; i < n; ++i) {
          const auto L = sky_dome_radiance({d[3 * i], d[3 * i + 1], d[3 * i + 2]});
          for (int c = 0; c < 3; ++c) out[3 * i + c] = L[c];
        }
        return to_numpy(std::move(out), {n, 3});
      },
      py::arg("directions"),
      "Radiance (n, 3) of the sky dome in world directions (n, 3) (x right, y up, z towards the camera):\n"
      "L = ((1 - y+) horizon + y+ zenith) * clamp(1 + ground_fade_rate * min(y, 0), 0, 1)\n"
      "    + glow_radiance * max(d . glow_direction, 0) ** glow_exponent, d normalised, y+ = max(y, 0).");

  m.def(
      "tone_map_srgb",
      [](const F32Array& img, float exposure) {
        std::vector<py::ssize_t> shape(img.shape(), img.shape() + img.ndim());
        std::vector<float> out;
        if (img.ndim() == 3 && (img.shape(2) == 2 || img.shape(2) == 4)) {
          Image in;
          in.height = int(img.shape(0));
          in.width = int(img.shape(1));
          in.channels = int(img.shape(2));
          in.pixels.assign(img.data(), img.data() + img.size());
          out = std::move(tone_map_srgb(in, exposure).pixels);
        } else {
          out = tone_map_srgb(img.data(), std::size_t(img.size()), exposure);
        }
        return to_numpy(std::move(out), shape);
      },
      py::arg("img"), py::arg("exposure") = 0.0f,
      "Display values: clamp(linear * 2^exposure, 0, 1) through the sRGB OETF. For an (H, W, 2) or\n"
      "(H, W, 4) array the last channel is alpha and is copied unchanged.");

  m.def(
      "linear_srgb_to_lab", [](const RowMatrixX3d& rgb) { return linear_srgb_to_lab(rgb); }, py::arg("rgb"),
      "(n, 3) linear sRGB -> (n, 3) CIELAB (D65).");
  m.def(
      "ciede2000", [](const RowMatrixX3d& lab1, const RowMatrixX3d& lab2) { return ciede2000(lab1, lab2); },
      py::arg("lab1"), py::arg("lab2"), "(n,) CIEDE2000 differences of two (n, 3) CIELAB arrays.");
}

}  // namespace python
}  // namespace brdfmix
