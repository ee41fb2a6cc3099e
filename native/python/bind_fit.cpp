// The Blender closure fit (lobe_model.h, lobe_fit.h) and its lookup texture (lut.h).
// Models cross the boundary as dicts: alphas (K,), roughness (K,), diffuse (W, 3), lobes (K, W, 3),
// smith_g ("height_correlated" | "separable"), with a sheen lobe sheen_sigma and sheen (W, 3), plus the
// fit report when produced by a fit.
#include <pybind11/stl.h>

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "bindings.h"
#include "brdfmix/base/error.h"
#include "brdfmix/brdf/tabular_brdf.h"
#include "brdfmix/fit/lobe_fit.h"
#include "brdfmix/fit/lut.h"
#include "brdfmix/render/sphere_renderer.h"

namespace brdfmix {
namespace python {
namespace {

using FArray = py::array_t<float, py::array::c_style | py::array::forcecast>;
using DArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using U8Array = py::array_t<uint8_t, py::array::c_style | py::array::forcecast>;

SmithG smith_from_name(const std::string& s) {
  if (s == "height_correlated") return SmithG::HeightCorrelated;
  if (s == "separable") return SmithG::Separable;
  throw InvalidArgument("smith_g must be 'height_correlated' (Blender >= 3.6) or 'separable' (Blender <= 3.5), got '" +
                        s + "'");
}
const char* smith_to_name(SmithG g) { return g == SmithG::HeightCorrelated ? "height_correlated" : "separable"; }

py::dict model_to_dict(const LobeModel& m) {
  py::dict d;
  const int K = m.n_lobes, W = m.n_bins;
  std::vector<double> rough;
  for (double a : m.alphas) rough.push_back(std::sqrt(a));
  d["alphas"] = to_numpy(std::vector<double>(m.alphas), {K});
  d["roughness"] = to_numpy(std::move(rough), {K});
  d["diffuse"] = to_numpy(std::vector<double>(m.diffuse), {W, 3});
  d["lobes"] = to_numpy(std::vector<double>(m.lobes), {K, W, 3});
  d["smith_g"] = smith_to_name(m.smith);
  if (m.has_sheen()) {
    d["sheen_sigma"] = m.sheen_sigma;
    d["sheen"] = to_numpy(std::vector<double>(m.sheen), {W, 3});
  }
  if (m.retro) d["retro"] = to_numpy(std::vector<double>(m.retro_colours), {W, 3});
  if (m.has_fresnel()) {
    d["fresnel_ior"] = m.fresnel_ior;
    d["fresnel"] = to_numpy(std::vector<double>(m.fresnel), {K, W, 3});
  }
  return d;
}

LobeModel model_from_dict(const py::dict& d) {
  for (const char* key : {"alphas", "diffuse", "lobes"})
    if (!d.contains(key)) throw InvalidArgument(std::string("model dict has no '") + key + "' entry");
  const DArray alphas = d["alphas"].cast<DArray>();
  const DArray diffuse = d["diffuse"].cast<DArray>();
  const DArray lobes = d["lobes"].cast<DArray>();
  if (alphas.ndim() != 1 || diffuse.ndim() != 2 || diffuse.shape(1) != 3)
    throw InvalidArgument("model dict: alphas must be (K,), diffuse (W, 3)");
  const int K = int(alphas.shape(0)), W = int(diffuse.shape(0));
  if (lobes.size() != py::ssize_t(K) * W * 3)
    throw InvalidArgument("model dict: lobes must be (K, W, 3) = (" + std::to_string(K) + ", " + std::to_string(W) +
                          ", 3)");
  LobeModel m(K, W,
              d.contains("smith_g") ? smith_from_name(d["smith_g"].cast<std::string>()) : SmithG::HeightCorrelated);
  m.alphas.assign(alphas.data(), alphas.data() + K);
  m.diffuse.assign(diffuse.data(), diffuse.data() + W * 3);
  m.lobes.assign(lobes.data(), lobes.data() + std::size_t(K) * W * 3);
  const double sigma = d.contains("sheen_sigma") && !d["sheen_sigma"].is_none() ? d["sheen_sigma"].cast<double>() : 0.0;
  if (sigma != 0) {
    if (!d.contains("sheen")) throw InvalidArgument("model dict has a sheen_sigma but no 'sheen' entry");
    const DArray sheen = d["sheen"].cast<DArray>();
    if (sheen.size() != py::ssize_t(W) * 3)
      throw InvalidArgument("model dict: sheen must be (W, 3) = (" + std::to_string(W) + ", 3)");
    m.set_sheen(sigma);
    m.sheen.assign(sheen.data(), sheen.data() + std::size_t(W) * 3);
  }
  if (d.contains("retro") && !d["retro"].is_none()) {
    const DArray retro = d["retro"].cast<DArray>();
    if (retro.size() != py::ssize_t(W) * 3)
      throw InvalidArgument("model dict: retro must be (W, 3) = (" + std::to_string(W) + ", 3)");
    m.set_retro(true);
    m.retro_colours.assign(retro.data(), retro.data() + std::size_t(W) * 3);
  }
  const double ior = d.contains("fresnel_ior") && !d["fresnel_ior"].is_none() ? d["fresnel_ior"].cast<double>() : 0.0;
  if (ior != 0) {
    if (!d.contains("fresnel")) throw InvalidArgument("model dict has a fresnel_ior but no 'fresnel' entry");
    const DArray fresnel = d["fresnel"].cast<DArray>();
    if (fresnel.size() != py::ssize_t(K) * W * 3)
      throw InvalidArgument("model dict: fresnel must be (K, W, 3) = (" + std::to_string(K) + ", " + std::to_string(W) +
                            ", 3)");
    m.set_fresnel(ior);
    m.fresnel.assign(fresnel.data(), fresnel.data() + std::size_t(K) * W * 3);
  }
  m.check();
  return m;
}

py::dict result_to_dict(const FitResult& r) {
  py::dict d = model_to_dict(r.model);
  const int W = r.model.n_bins;
  d["error"] = r.relative_error;
  d["objective"] = r.objective;
  d["per_bin_error"] = to_numpy(std::vector<double>(r.per_bin_error), {W});
  d["model_albedo"] = to_numpy(std::vector<double>(r.model_albedo), {W, 3});
  d["measured_albedo"] = to_numpy(std::vector<double>(r.measured_albedo), {W, 3});
  d["albedo_factors"] = to_numpy(std::vector<double>(r.albedo_factors), {W, 3});
  d["evaluations"] = r.evaluations;
  py::dict flags;
  flags["filled_bins"] = r.filled_bins;
  flags["capped_bins"] = r.capped_bins;
  flags["cap_factors"] = r.cap_factors;
  flags["fresnel_lowered_bins"] = r.fresnel_lowered_bins;
  flags["fresnel_lower_factors"] = r.fresnel_lower_factors;
  flags["measured_albedo_above_one"] = r.measured_albedo_above_one;
  d["flags"] = flags;
  return d;
}

// A LUT texture given as pixels (height, width, channels >= 3), top row first as in the file.
Image lut_image_from_numpy(const FArray& pixels) {
  if (pixels.ndim() != 3 || pixels.shape(2) < 3 || pixels.shape(2) > 4)
    throw FormatError("LUT image: pixels have shape " + shape_of(pixels) + "; expected (height, width, 3 or 4)");
  Image img;
  img.height = int(pixels.shape(0));
  img.width = int(pixels.shape(1));
  img.channels = int(pixels.shape(2));
  img.pixels.assign(pixels.data(), pixels.data() + pixels.size());
  return img;
}

// read_lut's and lut_from_sidecar's result: the model dict plus what the sidecar records.
py::dict lut_info_to_dict(const LutInfo& info) {
  py::dict d = model_to_dict(info.model);
  d["rows_per_term"] = info.rows_per_term;
  d["recipe_json"] = info.recipe_json;
  if (info.relative_error >= 0) {
    d["error"] = info.relative_error;
    d["objective"] = info.objective;
    d["per_bin_error"] = to_numpy(std::vector<double>(info.per_bin_error), {py::ssize_t(info.per_bin_error.size())});
    py::dict flags;
    flags["filled_bins"] = info.filled_bins;
    flags["capped_bins"] = info.capped_bins;
    d["flags"] = flags;
  }
  return d;
}

FitOptions make_options(int n_lobes, bool view_dependent, const std::string& smith_g,
                        const std::optional<std::vector<double>>& initial_alphas, double alpha_tolerance,
                        int max_evaluations, double objective_tolerance, bool match_albedo, const std::string& mapping,
                        bool sheen, double sheen_sigma, bool retro, double fresnel_ior, double fresnel_max,
                        bool fresnel_renderable, bool fresnel_exportable, double theta_d_weight_power,
                        double theta_d_weight_floor) {
  FitOptions o;
  if (mapping == "cbrt")
    o.mapping = ErrorMapping::CubeRoot;
  else if (mapping == "log")
    o.mapping = ErrorMapping::Log;
  else if (mapping == "linear")
    o.mapping = ErrorMapping::Linear;
  else
    throw InvalidArgument("mapping must be 'cbrt' (default), 'log' or 'linear', got '" + mapping + "'");
  o.n_lobes = n_lobes;
  o.view_dependent = view_dependent;
  o.smith = smith_from_name(smith_g);
  if (initial_alphas) o.initial_alphas = *initial_alphas;
  o.alpha_tolerance = alpha_tolerance;
  o.max_evaluations = max_evaluations;
  o.objective_tolerance = objective_tolerance;
  o.match_albedo = match_albedo;
  o.sheen = sheen;
  o.sheen_sigma = sheen_sigma;
  o.retro = retro;
  o.fresnel_ior = fresnel_ior;
  o.fresnel_max = fresnel_max;
  o.fresnel_renderable = fresnel_renderable;
  o.fresnel_exportable = fresnel_exportable;
  o.theta_d_weight_power = theta_d_weight_power;
  o.theta_d_weight_floor = theta_d_weight_floor;
  return o;
}

}  // namespace

void bind_fit(py::module_& m) {
  py::class_<FitSamples>(m, "FitSamples",
                         "One material's BRDF values on the fit's fixed sample set; combine linearly with "
                         "combine_fit_samples and fit with fit_lobes_from_samples.")
      .def_property_readonly("n_samples", [](const FitSamples& s) { return s.set->size(); })
      .def_property_readonly("n_bins", [](const FitSamples& s) { return s.set->n_bins; })
      .def_property_readonly(
          "values",
          [](const FitSamples& s) { return to_numpy(std::vector<float>(s.values), {py::ssize_t(s.set->size()), 3}); })
      .def_property_readonly(
          "valid",
          [](const FitSamples& s) { return to_numpy(std::vector<uint8_t>(s.valid), {py::ssize_t(s.set->size())}); })
      // The sample set's geometry, for independent checks of a fit: directions (local frame, z = n)
      // and quadrature weights (solid angle of wi) of every sample.
      .def_property_readonly(
          "wi",
          [](const FitSamples& s) { return to_numpy(std::vector<double>(s.set->wi), {py::ssize_t(s.set->size()), 3}); })
      .def_property_readonly("wo",
                             [](const FitSamples& s) {
                               const FitSampleSet& set = *s.set;
                               std::vector<double> wo(set.size() * 3);
                               for (int b = 0; b < set.n_bins; ++b)
                                 for (int i = set.bin_begin[b]; i < set.bin_begin[b + 1]; ++i)
                                   for (int c = 0; c < 3; ++c) wo[3 * i + c] = set.wo[3 * b + c];
                               return to_numpy(std::move(wo), {py::ssize_t(set.size()), 3});
                             })
      .def_property_readonly("weight",
                             [](const FitSamples& s) {
                               return to_numpy(std::vector<double>(s.set->weight), {py::ssize_t(s.set->size())});
                             })
      .def_property_readonly("n_theta_h", [](const FitSamples& s) { return s.set->n_theta_h; })
      .def_property_readonly("n_phi_h", [](const FitSamples& s) { return s.set->n_phi_h; });

  // The inverse of (values, valid): FitSamples stored on disk (core/live.py's sample cache).
  m.def(
      "fit_samples_from_arrays",
      [](const py::array_t<float, py::array::c_style | py::array::forcecast>& values,
         const py::array_t<uint8_t, py::array::c_style | py::array::forcecast>& valid, int n_bins, int n_theta_h,
         int n_phi_h) {
        FitSamples s;
        s.set = make_fit_sample_set(n_bins, n_theta_h, n_phi_h);
        const auto n = py::ssize_t(s.set->size());
        if (values.ndim() != 2 || values.shape(0) != n || values.shape(1) != 3 || valid.ndim() != 1 ||
            valid.shape(0) != n)
          throw InvalidArgument("fit samples: expected values (" + std::to_string(n) + ", 3) and valid (" +
                                std::to_string(n) + ",) for this sample set");
        s.values.assign(values.data(), values.data() + 3 * n);
        s.valid.assign(valid.data(), valid.data() + n);
        for (py::ssize_t i = 0; i < n; ++i)
          if (s.valid[std::size_t(i)] > 1 || !std::isfinite(s.values[std::size_t(3 * i)]) ||
              !std::isfinite(s.values[std::size_t(3 * i + 1)]) || !std::isfinite(s.values[std::size_t(3 * i + 2)]))
            throw InvalidArgument("fit samples: sample " + std::to_string(i) + " is not finite or its flag is not 0/1");
        return s;
      },
      py::arg("values"), py::arg("valid"), py::arg("n_bins") = 32, py::arg("n_theta_h") = 32, py::arg("n_phi_h") = 16,
      "FitSamples from the arrays FitSamples.values / .valid return (on make_fit_sample_set(n_bins, ...)).");

  m.def(
      "make_fit_samples",
      [](const FArray& values, const U8Array& valid, int n_bins, int n_theta_h, int n_phi_h) {
        const TabularBrdf t = table_from_numpy(values, valid);
        py::gil_scoped_release release;
        return sample_for_fit(t, make_fit_sample_set(n_bins, n_theta_h, n_phi_h));
      },
      py::arg("values"), py::arg("valid"), py::arg("n_bins") = 32, py::arg("n_theta_h") = 32, py::arg("n_phi_h") = 16,
      "FitSamples of a table: values (3, 90, 90, 180) float32 (1/sr), valid (90, 90, 180) uint8.");
  m.def(
      "combine_fit_samples",
      [](const std::vector<const FitSamples*>& members, const std::vector<double>& weights) {
        return combine_fit_samples(members, weights);
      },
      py::arg("samples"), py::arg("weights"), "sum_i weights[i] * samples[i] (valid where all members are).");
  m.def(
      "fit_lobes_from_samples",
      [](const FitSamples& s, int n_lobes, bool view_dependent, const std::string& smith_g,
         std::optional<std::vector<double>> initial_alphas, double alpha_tolerance, int max_evaluations,
         double objective_tolerance, bool match_albedo, const std::string& mapping, bool sheen, double sheen_sigma,
         bool retro, double fresnel_ior, double fresnel_max, bool fresnel_renderable, bool fresnel_exportable,
         double theta_d_weight_power, double theta_d_weight_floor) {
        const FitOptions o = make_options(n_lobes, view_dependent, smith_g, initial_alphas, alpha_tolerance,
                                          max_evaluations, objective_tolerance, match_albedo, mapping, sheen,
                                          sheen_sigma, retro, fresnel_ior, fresnel_max, fresnel_renderable,
                                          fresnel_exportable, theta_d_weight_power, theta_d_weight_floor);
        FitResult r;
        {
          py::gil_scoped_release release;
          r = fit_lobes(s, o);
        }
        return result_to_dict(r);
      },
      py::arg("samples"), py::arg("n_lobes") = 3, py::arg("view_dependent") = true,
      py::arg("smith_g") = "height_correlated", py::arg("initial_alphas") = py::none(),
      py::arg("alpha_tolerance") = 1e-4, py::arg("max_evaluations") = 400, py::arg("objective_tolerance") = 1e-10,
      py::arg("match_albedo") = true, py::arg("mapping") = "cbrt", py::arg("sheen") = false,
      py::arg("sheen_sigma") = 0.0, py::arg("retro") = false, py::arg("fresnel_ior") = 0.0,
      py::arg("fresnel_max") = 0.0, py::arg("fresnel_renderable") = false, py::arg("fresnel_exportable") = false,
      py::arg("theta_d_weight_power") = 0.0, py::arg("theta_d_weight_floor") = 0.1,
      "Fit Lambert + n_lobes GGX lobes (colours per cos(theta_o) bin if view_dependent) to FitSamples. "
      "initial_alphas warm-starts the roughness search (e.g. the previous fit's alphas). sheen adds an "
      "Ashikhmin velvet lobe (its sigma searched, or sheen_sigma when > 0). retro adds an Oren-Nayar "
      "(roughness 1) term; fresnel_ior > 0 a Fresnel-weighted colour per lobe (measured options, off by default); "
      "fresnel_renderable keeps those within what one Principled closure per lobe renders; fresnel_exportable "
      "also within what MaterialX's generalized_schlick_bsdf + dielectric_bsdf split renders. "
      "theta_d_weight_power > 0 (in [0, 2]) multiplies the objective's solid-angle weights by "
      "clamp(sin(2 theta_d), theta_d_weight_floor, 1)^(-power) (a measured experiment, off by default).");
  m.def(
      "fit_lobes",
      [](const FArray& values, const U8Array& valid, int n_lobes, int n_bins, bool view_dependent,
         const std::string& smith_g, std::optional<std::vector<double>> initial_alphas, double alpha_tolerance,
         int max_evaluations, double objective_tolerance, bool match_albedo, const std::string& mapping, bool sheen,
         double sheen_sigma, bool retro, double fresnel_ior, double fresnel_max, bool fresnel_renderable,
         bool fresnel_exportable, double theta_d_weight_power, double theta_d_weight_floor) {
        const TabularBrdf t = table_from_numpy(values, valid);
        const FitOptions o = make_options(n_lobes, view_dependent, smith_g, initial_alphas, alpha_tolerance,
                                          max_evaluations, objective_tolerance, match_albedo, mapping, sheen,
                                          sheen_sigma, retro, fresnel_ior, fresnel_max, fresnel_renderable,
                                          fresnel_exportable, theta_d_weight_power, theta_d_weight_floor);
        FitResult r;
        {
          py::gil_scoped_release release;
          r = fit_lobes(t, o, n_bins);
        }
        return result_to_dict(r);
      },
      py::arg("values"), py::arg("valid"), py::arg("n_lobes") = 3, py::arg("n_bins") = 32,
      py::arg("view_dependent") = true, py::arg("smith_g") = "height_correlated",
      py::arg("initial_alphas") = py::none(), py::arg("alpha_tolerance") = 1e-4, py::arg("max_evaluations") = 400,
      py::arg("objective_tolerance") = 1e-10, py::arg("match_albedo") = true, py::arg("mapping") = "cbrt",
      py::arg("sheen") = false, py::arg("sheen_sigma") = 0.0, py::arg("retro") = false, py::arg("fresnel_ior") = 0.0,
      py::arg("fresnel_max") = 0.0, py::arg("fresnel_renderable") = false, py::arg("fresnel_exportable") = false,
      py::arg("theta_d_weight_power") = 0.0, py::arg("theta_d_weight_floor") = 0.1,
      "Fit the Blender closure model to a full table: values (3, 90, 90, 180) float32, valid (90, 90, 180) uint8. "
      "Returns a dict: alphas, roughness, diffuse (W, 3), lobes (K, W, 3), smith_g, error, objective, "
      "per_bin_error (W,), model_albedo, measured_albedo, albedo_factors (W, 3), evaluations, flags. "
      "match_albedo rescales each bin's colours so the model's directional albedo equals the measured one. "
      "mapping: the objective's compressive mapping, 'cbrt' (default), 'log' or 'linear' (error is always cube-root).");
  m.def(
      "lobe_objective",
      [](const py::dict& model, const FitSamples& s) {
        const LobeModel lm = model_from_dict(model);
        std::vector<double> per_bin;
        double rel = 0;
        const double obj = lobe_objective(lm, s, &per_bin, &rel);
        return py::make_tuple(obj, rel, to_numpy(std::move(per_bin), {lm.n_bins}));
      },
      py::arg("model"), py::arg("samples"), "(objective, relative_error, per_bin_error) of a model on FitSamples.");
  m.def(
      "evaluate_lobes",
      [](const py::dict& model, const DArray& wi, const DArray& wo) {
        const LobeModel lm = model_from_dict(model);
        if (wi.ndim() != 2 || wi.shape(1) != 3 || wo.ndim() != 2 || wo.shape(1) != 3 || wi.shape(0) != wo.shape(0))
          throw InvalidArgument("wi and wo must both have shape (n, 3)");
        const py::ssize_t n = wi.shape(0);
        std::vector<double> out(std::size_t(n) * 3);
        for (py::ssize_t i = 0; i < n; ++i) lm.eval(wi.data() + 3 * i, wo.data() + 3 * i, &out[3 * i]);
        return to_numpy(std::move(out), {n, 3});
      },
      py::arg("model"), py::arg("wi"), py::arg("wo"),
      "RGB BRDF (1/sr) of a model dict at unit local directions (n, 3).");
  m.def(
      "render_lobe_sphere",
      [](const py::dict& model, int width, int height, const LightList& lights, const py::object& environment,
         int env_samples, int env_albedo_nodes, double margin, int supersampling, bool return_info) -> py::object {
        const LobeModel lm = model_from_dict(model);
        const SphereRenderOptions o = render_options(width, height, lights, environment, env_samples, env_albedo_nodes,
                                                     margin, supersampling, "render_lobe_sphere");
        SphereRender r;
        {
          py::gil_scoped_release release;
          r = render_sphere(lm, o);
        }
        py::array_t<float> image = to_numpy(std::move(r.image.pixels), {height, width, 4});
        if (!return_info) return std::move(image);
        py::dict info;
        info["mask"] = to_numpy(std::move(r.mask), {height, width});
        info["evaluations"] = r.evaluations;
        info["pixel_size"] = r.pixel_size;
        info["env_samples_used"] = r.env_samples_used;
        return py::make_tuple(image, info);
      },
      py::arg("model"), py::arg("width") = 256, py::arg("height") = 256, py::arg("lights") = LightList{},
      py::arg("environment") = py::none(), py::arg("env_samples") = 1024, py::arg("env_albedo_nodes") = 0,
      py::arg("margin") = 0.02, py::arg("supersampling") = 1, py::arg("return_info") = false,
      "render_sphere (same camera, lights, environment and arguments) shading with a lobe model dict\n"
      "instead of a table: what the Blender node group should show. Returns (height, width, 4) float32.");
  m.def(
      "bake_lut",
      [](const py::dict& model, const std::string& exr_path, const std::string& json_path,
         const std::string& recipe_json) {
        const LobeModel lm = model_from_dict(model);
        FitResult fit;
        const bool has_fit = model.contains("error");
        if (has_fit) {
          fit.relative_error = model["error"].cast<double>();
          fit.objective = model.contains("objective") ? model["objective"].cast<double>() : -1.0;
          if (model.contains("per_bin_error")) fit.per_bin_error = model["per_bin_error"].cast<std::vector<double>>();
          if (model.contains("flags")) {
            const py::dict f = model["flags"].cast<py::dict>();
            if (f.contains("filled_bins")) fit.filled_bins = f["filled_bins"].cast<std::vector<int>>();
            if (f.contains("capped_bins")) fit.capped_bins = f["capped_bins"].cast<std::vector<int>>();
            if (f.contains("cap_factors")) fit.cap_factors = f["cap_factors"].cast<std::vector<double>>();
            if (f.contains("measured_albedo_above_one"))
              fit.measured_albedo_above_one = f["measured_albedo_above_one"].cast<std::vector<int>>();
          }
        }
        py::gil_scoped_release release;
        bake_lut(lm, exr_path, json_path, recipe_json, has_fit ? &fit : nullptr);
      },
      py::arg("model"), py::arg("exr_path"), py::arg("json_path"), py::arg("recipe_json") = "",
      "Write the lookup texture (float EXR, layout in lut.h) and its JSON sidecar, atomically.");
  m.def(
      "read_lut",
      [](const std::string& exr_path, const std::string& json_path) {
        LutInfo info;
        {
          py::gil_scoped_release release;
          info = read_lut(exr_path, json_path);
        }
        return lut_info_to_dict(info);
      },
      py::arg("exr_path"), py::arg("json_path"), "Read a LUT and sidecar written by bake_lut back into a model dict.");
  // The LUT decoder (lut.h) on pixels already in memory (a Blender image), once with its sidecar
  // and once with the alphas a material records: the same checks and errors as read_lut.
  m.def(
      "lut_from_sidecar",
      [](const std::string& sidecar_json, const FArray& pixels, const std::string& name) {
        const Image image = lut_image_from_numpy(pixels);
        return lut_info_to_dict(lut_from_sidecar(sidecar_json, name, [&](std::size_t max_values) {
          if (image.pixels.size() > max_values)
            throw FormatError("LUT image '" + name + "' holds " + std::to_string(image.pixels.size()) +
                              " values; its sidecar allows at most " + std::to_string(max_values));
          return image;
        }));
      },
      py::arg("sidecar_json"), py::arg("pixels"), py::arg("name") = "sidecar",
      "read_lut on a sidecar's JSON text and the texture's pixels (height, width, 3 or 4) float32, top row "
      "first; `name` names the sidecar in errors.");
  m.def(
      "lut_model_from_pixels",
      [](const FArray& pixels, const std::vector<double>& alphas, const std::string& smith_g, int rows_per_term,
         double sheen_sigma, double fresnel_ior) {
        const Image image = lut_image_from_numpy(pixels);
        return model_to_dict(lobe_model_from_lut_image(image, alphas, image.width, smith_from_name(smith_g),
                                                       rows_per_term, sheen_sigma, fresnel_ior));
      },
      py::arg("pixels"), py::arg("alphas"), py::arg("smith_g") = "height_correlated",
      py::arg("rows_per_term") = kLutRowsPerTerm, py::arg("sheen_sigma") = 0.0, py::arg("fresnel_ior") = 0.0,
      "The model dict of a LUT texture's pixels (height, width, 3 or 4) float32, top row first, with these "
      "alphas (and sheen sigma / Fresnel IOR, 0 = none: their terms follow the lobes'): one colour per column, "
      "FormatError unless every term's rows agree.");
}

}  // namespace python
}  // namespace brdfmix
