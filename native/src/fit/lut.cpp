#include "brdfmix/fit/lut.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "../io/json_integer.h"
#include "brdfmix/base/atomic_file.h"
#include "brdfmix/base/error.h"
#include "brdfmix/base/regular_file.h"

namespace brdfmix {
namespace {

using json = nlohmann::json;

const char* smith_name(SmithG g) { return g == SmithG::HeightCorrelated ? "height_correlated" : "separable"; }

// n_last: the last term's index (n_terms - 1).
int file_row_of_term(int t, int n_last, int p) { return (n_last - t) * p; }

}  // namespace

Image lut_image(const LobeModel& model, int rows_per_term) {
  model.check();
  // The retro term is a measured fit option (docs/FIDELITY.md) that Blender's Oren-Nayar does not
  // compute alike in every version: no node-group layout, so refuse it rather than write a LUT the
  // sidecar would misread. Fresnel terms are carried when the node group can render them exactly.
  if (model.retro) throw InvalidArgument("lut_image: the model has a retro term, which the LUT layout does not carry");
  check_fresnel_renderable(model);
  if (rows_per_term < 1)
    throw InvalidArgument("lut_image: rows_per_term must be >= 1, got " + std::to_string(rows_per_term));
  const int T = model.n_terms();
  Image img;
  img.width = model.n_bins;
  img.height = T * rows_per_term;
  img.channels = 3;
  img.pixels.assign(std::size_t(img.width) * img.height * 3, 0.0f);
  for (int t = 0; t < T; ++t)
    for (int r = 0; r < rows_per_term; ++r) {
      const int row = file_row_of_term(t, T - 1, rows_per_term) + r;
      for (int b = 0; b < model.n_bins; ++b)
        for (int c = 0; c < 3; ++c) img.pixels[(std::size_t(row) * img.width + b) * 3 + c] = float(model.term(t, b)[c]);
    }
  return img;
}

LobeModel lobe_model_from_lut_image(const Image& image, const std::vector<double>& alphas, int n_bins, SmithG smith,
                                    int rows_per_term, double sheen_sigma, double fresnel_ior) {
  const int K = int(alphas.size());
  const int T = K + 1 + (sheen_sigma > 0 ? 1 : 0) + (fresnel_ior > 0 ? K : 0);
  // Sizes first (64-bit, so no product overflows), then the model's allocation.
  if (K > 4 || n_bins < 1 || rows_per_term < 1 || image.width != n_bins ||
      (long long)image.height != (long long)T * rows_per_term || image.channels < 3)
    throw FormatError("LUT image is " + std::to_string(image.width) + "x" + std::to_string(image.height) + "x" +
                      std::to_string(image.channels) + "; expected " + std::to_string(n_bins) + "x" +
                      std::to_string((long long)T * rows_per_term) + " with >= 3 channels for " + std::to_string(K) +
                      " lobes" + (sheen_sigma > 0 ? " + sheen" : "") +
                      (fresnel_ior > 0 ? " + " + std::to_string(K) + " Fresnel terms, " : ", ") +
                      std::to_string(n_bins) + " bins, " + std::to_string(rows_per_term) + " rows per term");
  if (image.pixels.size() != std::size_t(image.width) * std::size_t(image.height) * std::size_t(image.channels))
    throw FormatError("LUT image holds " + std::to_string(image.pixels.size()) +
                      " values, not width x height x channels");
  LobeModel m(K, n_bins, smith);
  m.alphas = alphas;
  try {
    m.set_sheen(sheen_sigma);
    m.set_fresnel(fresnel_ior);
  } catch (const InvalidArgument& e) {
    throw FormatError(std::string("LUT: ") + e.what());
  }
  const int ch = image.channels;
  for (int t = 0; t < T; ++t)
    for (int r = 0; r < rows_per_term; ++r) {
      const int row = file_row_of_term(t, T - 1, rows_per_term) + r;
      for (int b = 0; b < n_bins; ++b)
        for (int c = 0; c < 3; ++c) {
          const double v = image.pixels[(std::size_t(row) * image.width + b) * ch + c];
          if (r == 0) {
            m.term(t, b)[c] = v;
          } else if (v != m.term(t, b)[c]) {
            throw FormatError("LUT image row " + std::to_string(row) + " differs from the other rows of term " +
                              std::to_string(t) + " at column " + std::to_string(b) + ": not a brdfmix LUT layout");
          }
        }
    }
  m.check();
  try {
    check_fresnel_renderable(m);  // what bake_lut wrote; anything else the node group would misrender
  } catch (const InvalidArgument& e) {
    throw FormatError(std::string("LUT: ") + e.what());
  }
  return m;
}

void bake_lut(const LobeModel& model, const std::string& exr_path, const std::string& json_path,
              const std::string& recipe_json, const FitResult* fit, int rows_per_term) {
  model.check();
  json recipe = nullptr;
  if (!recipe_json.empty()) {
    try {
      recipe = json::parse(recipe_json);
    } catch (const json::exception& e) {
      throw InvalidArgument(std::string("bake_lut: recipe is not valid JSON: ") + e.what());
    }
  }
  const int T = model.n_terms();
  json j;
  j["format"] = "brdfmix-lut";
  j["version"] = 1;
  j["n_lobes"] = model.n_lobes;
  j["n_bins"] = model.n_bins;
  j["alphas"] = model.alphas;
  std::vector<double> roughness;
  for (double a : model.alphas) roughness.push_back(std::sqrt(a));
  j["roughness"] = roughness;  // Blender's Roughness socket: alpha = roughness^2
  j["distribution"] = "GGX";
  j["smith_g"] = smith_name(model.smith);
  std::vector<std::string> terms{"diffuse"};
  std::vector<double> v_centre{0.5 / T};
  for (int k = 0; k < model.n_lobes; ++k) {
    terms.push_back("lobe" + std::to_string(k + 1));
    v_centre.push_back((k + 1.5) / T);
  }
  if (model.has_sheen()) {  // an Ashikhmin velvet lobe (Velvet BSDF / Sheen BSDF, Ashikhmin) of this sigma
    j["sheen_sigma"] = model.sheen_sigma;
    terms.push_back("sheen");
    v_centre.push_back((model.n_lobes + 1.5) / T);
  }
  if (model.has_fresnel()) {  // lobe k's Fresnel-weighted colour c_fk, multiplying GGX_k S(wi.h; ior)
    j["fresnel_ior"] = model.fresnel_ior;
    for (int k = 0; k < model.n_lobes; ++k) {
      terms.push_back("fresnel" + std::to_string(k + 1));
      v_centre.push_back((model.fresnel_term(k) + 0.5) / T);
    }
  }
  j["layout"] = {{"width", model.n_bins},          {"height", T * rows_per_term},
                 {"rows_per_term", rows_per_term}, {"terms", terms},
                 {"v_centre", v_centre},           {"u", "cos_theta_o"},
                 {"interpolation", "Linear"},      {"extension", "EXTEND"},
                 {"colorspace", "Non-Color"}};
  if (fit) {
    json per_bin = json::array();
    for (double e : fit->per_bin_error) per_bin.push_back(std::isfinite(e) ? json(e) : json(nullptr));
    j["fit"] = {{"relative_error", fit->relative_error},
                {"objective", fit->objective},
                {"per_bin_error", per_bin},
                {"capped_bins", fit->capped_bins},
                {"cap_factors", fit->cap_factors},
                {"filled_bins", fit->filled_bins},
                {"measured_albedo_above_one", fit->measured_albedo_above_one}};
  }
  j["recipe"] = recipe;
  write_image(exr_path, lut_image(model, rows_per_term));
  const std::string text = j.dump(2);
  write_file_atomically(json_path, [&](std::ostream& os) { os << text << "\n"; });
}

LutInfo lut_from_sidecar(const std::string& sidecar_text, const std::string& json_name,
                         const std::function<Image(std::size_t max_values)>& load_image) {
  json j;
  try {
    j = json::parse(sidecar_text);
  } catch (const json::exception& e) {
    throw FormatError("LUT sidecar '" + json_name + "' is not valid JSON: " + e.what());
  }
  LutInfo info;
  try {
    if (!j.is_object() || j.value("format", std::string()) != "brdfmix-lut")
      throw FormatError("'" + json_name + "' is not a brdfmix LUT sidecar (no \"format\": \"brdfmix-lut\")");
    const std::string field = "'" + json_name + "' field ";
    const int n_lobes = json_integer<int>(j.at("n_lobes"), field + "n_lobes");
    const int n_bins = json_integer<int>(j.at("n_bins"), field + "n_bins");
    // Ranges before any allocation sized by them.
    if (n_lobes < 0 || n_lobes > 4)
      throw FormatError("'" + json_name + "' has n_lobes = " + std::to_string(n_lobes) +
                        "; brdfmix LUTs have 0..4 lobes");
    if (n_bins < 1 || n_bins > kMaxLutBins)
      throw FormatError("'" + json_name + "' has n_bins = " + std::to_string(n_bins) + "; expected 1.." +
                        std::to_string(kMaxLutBins));
    const auto alphas = j.at("alphas").get<std::vector<double>>();
    if (int(alphas.size()) != n_lobes)
      throw FormatError("'" + json_name + "' lists " + std::to_string(alphas.size()) + " alphas for " +
                        std::to_string(n_lobes) + " lobes");
    const std::string smith = j.at("smith_g").get<std::string>();
    if (smith != "height_correlated" && smith != "separable")
      throw FormatError("'" + json_name + "' has unknown smith_g '" + smith + "'");
    info.rows_per_term = json_integer<int>(j.at("layout").at("rows_per_term"), field + "layout.rows_per_term");
    if (info.rows_per_term < 1 || info.rows_per_term > kMaxLutRowsPerTerm)
      throw FormatError("'" + json_name + "' has layout.rows_per_term = " + std::to_string(info.rows_per_term) +
                        "; expected 1.." + std::to_string(kMaxLutRowsPerTerm));
    const SmithG g = smith == "separable" ? SmithG::Separable : SmithG::HeightCorrelated;
    const double sheen_sigma = j.contains("sheen_sigma") ? j["sheen_sigma"].get<double>() : 0.0;
    if (!(sheen_sigma == 0 || (sheen_sigma >= kMinSheenSigma && sheen_sigma <= kMaxSheenSigma)))
      throw FormatError("'" + json_name + "' has sheen_sigma = " + std::to_string(sheen_sigma) +
                        "; expected 0.01..1 (or no entry)");
    const double fresnel_ior = j.contains("fresnel_ior") ? j["fresnel_ior"].get<double>() : 0.0;
    if (!(fresnel_ior == 0 || (fresnel_ior >= kMinFresnelIor && fresnel_ior <= kMaxFresnelIor)))
      throw FormatError("'" + json_name + "' has fresnel_ior = " + std::to_string(fresnel_ior) + "; expected " +
                        std::to_string(kMinFresnelIor) + ".." + std::to_string(kMaxFresnelIor) + " (or no entry)");
    const int n_terms = n_lobes + 1 + (sheen_sigma > 0 ? 1 : 0) + (fresnel_ior > 0 ? n_lobes : 0);
    // RGBA at most: the texture may not hold more values than the layout needs.
    const std::size_t max_values = std::size_t(n_bins) * std::size_t(n_terms) * std::size_t(info.rows_per_term) * 4;
    const Image image = load_image(max_values);
    try {
      info.model = lobe_model_from_lut_image(image, alphas, n_bins, g, info.rows_per_term, sheen_sigma, fresnel_ior);
    } catch (const Error& e) {  // name the sidecar whose layout the texture does not fit
      throw FormatError("'" + json_name + "': " + e.what());
    }
    if (j.contains("recipe") && !j["recipe"].is_null()) info.recipe_json = j["recipe"].dump();
    if (j.contains("fit")) {
      const json& f = j["fit"];
      info.relative_error = f.at("relative_error").get<double>();
      info.objective = f.at("objective").get<double>();
      for (const auto& e : f.at("per_bin_error"))
        info.per_bin_error.push_back(e.is_null() ? std::nan("") : e.get<double>());
      info.capped_bins = json_integers<int>(f.at("capped_bins"), field + "fit.capped_bins");
      info.filled_bins = json_integers<int>(f.at("filled_bins"), field + "fit.filled_bins");
    }
  } catch (const json::exception& e) {
    throw FormatError("LUT sidecar '" + json_name + "' misses or mistypes a field: " + e.what());
  }
  return info;
}

LutInfo read_lut(const std::string& exr_path, const std::string& json_path) {
  const std::string text = read_regular_file(json_path, kMaxLutSidecarBytes);
  return lut_from_sidecar(text, json_path, [&](std::size_t max_values) { return read_image(exr_path, max_values); });
}

}  // namespace brdfmix
