#include "brdfmix/io/nbrdf.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/base/regular_file.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/io/nbrdf_hdf5.h"
#include "brdfmix/io/nbrdf_kernel.h"
#include "json_integer.h"

namespace brdfmix {
namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------------------------------------
// Forward pass

// max(y, 0) into out[c * stride] for the three channels y[c * ldy]; returns false (values 0) when
// a channel is not finite. `clamped` is raised when a valid sample had a negative channel.
inline bool finish_sample(const float* y, std::size_t ldy, float* out, std::size_t stride, std::size_t& clamped) {
  const float y0 = y[0], y1 = y[ldy], y2 = y[2 * ldy];
  if (!(std::isfinite(y0) && std::isfinite(y1) && std::isfinite(y2))) {
    out[0] = out[stride] = out[2 * stride] = 0.0f;
    return false;
  }
  clamped += (y0 < 0.0f) | (y1 < 0.0f) | (y2 < 0.0f);
  out[0] = y0 < 0.0f ? 0.0f : y0;
  out[stride] = y1 < 0.0f ? 0.0f : y1;
  out[2 * stride] = y2 < 0.0f ? 0.0f : y2;
  return true;
}

// The network input of half/difference angles with phi_h = 0, computed in double then rounded;
// x[i * ld] is input i.
inline void input_column(double th, double td, double pd, float* x, std::size_t ld) {
  const double st = std::sin(td);
  x[0] = float(std::sin(th));
  x[ld] = 0.0f;
  x[2 * ld] = float(std::cos(th));
  x[3 * ld] = float(st * std::cos(pd));
  x[4 * ld] = float(st * std::sin(pd));
  x[5 * ld] = float(std::cos(td));
}

constexpr std::size_t kPerThetaH = std::size_t(merl::kThetaD) * merl::kPhiD;  // 16,200 samples per theta_h

// The MERL-grid inputs, shared by every network and computed once per process, factored: the 3
// theta_h inputs of each of the 90 theta_h bins, and the 3 (theta_d, phi_d) inputs of the 16,200
// (theta_d, phi_d) bins stored feature-major (~200 KB instead of the 35 MB full input matrix):
// copying 6 floats into a batch costs little next to the 630 multiply-adds of a sample.
struct GridInputs {
  std::vector<float> half;  // kThetaH * 3: sin th, 0, cos th
  std::vector<float> diff;  // 3 * kPerThetaH: [sin td cos pd...], [sin td sin pd...], [cos td...]
  GridInputs() : half(std::size_t(merl::kThetaH) * 3), diff(3 * kPerThetaH) {
    float x[6];
    for (int i = 0; i < merl::kThetaH; ++i) {
      input_column(merl::theta_h_of_bin(i), 0.0, 0.0, x, 1);
      for (int c = 0; c < 3; ++c) half[std::size_t(i) * 3 + c] = x[c];
    }
    for (int j = 0; j < merl::kThetaD; ++j)
      for (int k = 0; k < merl::kPhiD; ++k) {
        input_column(0.0, merl::theta_d_of_bin(j), merl::phi_d_of_bin(k), x, 1);
        const std::size_t r = std::size_t(j) * merl::kPhiD + k;
        for (int c = 0; c < 3; ++c) diff[c * kPerThetaH + r] = x[3 + c];
      }
  }
  // x[i * ld] = input i of flat sample index s (merl::sample_index order).
  void fill(std::size_t s, float* x, std::size_t ld) const { fill_range(s, 1, x, ld); }
  // x[i * ld + r] = input i of sample s + r, r < rows: runs of one theta_h bin, whose (theta_d,
  // phi_d) inputs are contiguous (a division per sample cost as much as a third of the AVX2 pass).
  void fill_range(std::size_t s, std::size_t rows, float* x, std::size_t ld) const {
    for (std::size_t r = 0; r < rows;) {
      const std::size_t ih = (s + r) / kPerThetaH, d = (s + r) % kPerThetaH;
      const std::size_t run = std::min(rows - r, kPerThetaH - d);
      const float* h = &half[ih * 3];
      for (int c = 0; c < 3; ++c) {
        std::fill_n(x + c * ld + r, run, h[c]);
        std::copy_n(&diff[c * kPerThetaH + d], run, x + (3 + c) * ld + r);
      }
      r += run;
    }
  }
};

const GridInputs& grid_inputs() {
  static const GridInputs inputs;  // thread-safe one-time initialisation (C++11 magic statics)
  return inputs;
}

using ForwardFn = void (*)(const NbrdfLayers&, const float*, std::size_t, std::size_t, float*, std::size_t);

// The kernel picked once per call (CPU features + BRDFMIX_SIMD, nbrdf_kernel.h).
ForwardFn active_forward() {
  return nbrdf_active_kernel() == NbrdfKernel::kAvx2 ? nbrdf_forward_avx2 : nbrdf_forward_portable;
}

NbrdfLayers layers_of(const NbrdfNetwork& net) {
  return NbrdfLayers{NbrdfNetwork::kInputs, net.W1().data(), net.b1().data(), net.W2().data(),
                     net.b2().data(),       net.W3().data(), net.b3().data()};
}

// Feature-major scratch of one batch: 6 x kBatch inputs, 3 x kBatch outputs.
struct Workspace {
  std::vector<float> x = std::vector<float>(NbrdfNetwork::kInputs * NbrdfNetwork::kBatch);
  std::vector<float> y = std::vector<float>(NbrdfNetwork::kOutputs * NbrdfNetwork::kBatch);
};

// ---------------------------------------------------------------------------------------------
// Loading

std::string quoted(const fs::path& p) { return "'" + p.u8string() + "'"; }

// One Dense layer as the .json describes it.
struct DenseSpec {
  std::string name;
  long long units = 0;
};

// Minimal base64 decoder for the marshalled Lambda body (only to confirm it is the exp layer).
std::string base64_decode(const std::string& in) {
  std::string out;
  // Unsigned and masked: only the last 14 bits are ever used, and a signed shift would overflow
  // on any input longer than five characters (undefined; found by the fuzz harness).
  uint32_t value = 0;
  int bits = -8;
  for (unsigned char ch : in) {
    int v;
    if (ch >= 'A' && ch <= 'Z')
      v = ch - 'A';
    else if (ch >= 'a' && ch <= 'z')
      v = ch - 'a' + 26;
    else if (ch >= '0' && ch <= '9')
      v = ch - '0' + 52;
    else if (ch == '+')
      v = 62;
    else if (ch == '/')
      v = 63;
    else
      continue;  // '=' padding and line breaks
    value = ((value << 6) | uint32_t(v)) & 0xFFFFFFu;
    bits += 6;
    if (bits >= 0) {
      out.push_back(char((value >> bits) & 0xFF));
      bits -= 8;
    }
  }
  return out;
}

// The Dense layers of a Keras Sequential model: Dense relu, Dense relu, Dense linear, Lambda exp.
std::vector<DenseSpec> parse_architecture(const std::string& text, const std::string& json_name, long long& input_dim) {
  const std::string where = "NBRDF architecture file '" + json_name + "'";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(where + " is not valid JSON: " + e.what());
  }
  try {
    if (!j.is_object() || j.value("class_name", "") != "Sequential")
      throw FormatError(where + " is not a Keras Sequential model (no \"class_name\": \"Sequential\")");
    const nlohmann::json& config = j.at("config");
    // Keras 2.2.4 writes {"name", "layers"}; Keras <= 2.2.2 writes the layer list directly.
    const nlohmann::json& layers = config.is_array() ? config : config.at("layers");
    if (!layers.is_array() || layers.size() != 4)
      throw FormatError(where + " must list 4 layers (Dense, Dense, Dense, Lambda); it lists " +
                        std::to_string(layers.is_array() ? layers.size() : 0));
    static const char* kActivation[3] = {"relu", "relu", "linear"};
    std::vector<DenseSpec> dense;
    for (int l = 0; l < 3; ++l) {
      const nlohmann::json& layer = layers.at(l);
      const std::string cls = layer.at("class_name").get<std::string>();
      const nlohmann::json& c = layer.at("config");
      if (cls != "Dense")
        throw FormatError(where + ": layer " + std::to_string(l + 1) + " is " + cls + ", expected Dense");
      const std::string act = c.at("activation").get<std::string>();
      if (act != kActivation[l])
        throw FormatError(where + ": layer " + std::to_string(l + 1) + " has activation '" + act + "', expected '" +
                          kActivation[l] + "'");
      if (!c.value("use_bias", true))
        throw FormatError(where + ": layer " + std::to_string(l + 1) + " has no bias; the networks have biases");
      DenseSpec spec{c.at("name").get<std::string>(),
                     json_integer<long long>(c.at("units"), where + ": layer " + std::to_string(l + 1) + "'s units")};
      if (spec.name.empty() || spec.name.find('/') != std::string::npos)
        throw FormatError(where + ": layer " + std::to_string(l + 1) + " has an unusable name '" + spec.name + "'");
      if (l == 0) {
        const nlohmann::json& shape = c.at("batch_input_shape");
        if (!shape.is_array() || shape.size() != 2 || !shape.at(1).is_number_integer())
          throw FormatError(where + ": the first layer's batch_input_shape must be [null, 6]");
        input_dim = json_integer<long long>(shape.at(1), where + ": the first layer's batch_input_shape[1]");
      }
      dense.push_back(std::move(spec));
    }
    const nlohmann::json& last = layers.at(3);
    if (last.at("class_name").get<std::string>() != "Lambda")
      throw FormatError(where + ": layer 4 must be the Lambda exp(x) - 1, found " +
                        last.at("class_name").get<std::string>());
    const nlohmann::json& fn = last.at("config").at("function");
    const std::string code = fn.is_array() && !fn.empty() && fn.at(0).is_string() ? fn.at(0).get<std::string>() : "";
    if (base64_decode(code).find("exp") == std::string::npos)
      throw FormatError(where + ": the Lambda layer does not call exp; brdfmix reads only exp(x) - 1 outputs");
    return dense;
  } catch (const nlohmann::json::exception& e) {
    throw FormatError(where + " is not the published Keras layout: " + e.what());
  }
}

// A float dataset's place in the file, shape and values (C order).
struct Dataset {
  Hdf5Dataset info;
  std::vector<float> values;
};

void check_finite(const Dataset& d, const std::string& where) {
  for (std::size_t i = 0; i < d.values.size(); ++i)
    if (!std::isfinite(d.values[i]))
      throw FormatError(where + ": dataset '" + d.info.path + "' holds a non-finite weight (" +
                        std::to_string(d.values[i]) + " at flat index " + std::to_string(i) + ")");
}

std::string shape_text(const std::vector<uint64_t>& dims) {
  std::string s = "(";
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + (dims.size() == 1 ? ",)" : ")");
}

}  // namespace

// -----------------------------------------------------------------------------------------------

NbrdfNetwork::NbrdfNetwork(Matrix W1, Vector b1, Matrix W2, Vector b2, Matrix W3, Vector b3)
    : W1_(std::move(W1)),
      W2_(std::move(W2)),
      W3_(std::move(W3)),
      b1_(std::move(b1)),
      b2_(std::move(b2)),
      b3_(std::move(b3)) {
  auto check = [](const char* what, Eigen::Index r, Eigen::Index c, Eigen::Index er, Eigen::Index ec) {
    if (r != er || c != ec)
      throw InvalidArgument(std::string("NbrdfNetwork: ") + what + " must be " + std::to_string(er) + " x " +
                            std::to_string(ec) + ", got " + std::to_string(r) + " x " + std::to_string(c));
  };
  check("W1", W1_.rows(), W1_.cols(), kInputs, kHidden);
  check("b1", 1, b1_.size(), 1, kHidden);
  check("W2", W2_.rows(), W2_.cols(), kHidden, kHidden);
  check("b2", 1, b2_.size(), 1, kHidden);
  check("W3", W3_.rows(), W3_.cols(), kHidden, kOutputs);
  check("b3", 1, b3_.size(), 1, kOutputs);
  const bool finite =
      W1_.allFinite() && W2_.allFinite() && W3_.allFinite() && b1_.allFinite() && b2_.allFinite() && b3_.allFinite();
  if (!finite) throw InvalidArgument("NbrdfNetwork: weights must be finite");
}

NbrdfNetwork NbrdfNetwork::load(const std::string& h5_path) {
  const fs::path h5 = fs::u8path(h5_path);
  fs::path json = h5;
  json.replace_extension(".json");
  std::error_code ec;
  if (!fs::exists(h5, ec)) throw IoError("NBRDF weights file " + quoted(h5) + " does not exist or is not a file");
  if (!fs::exists(json, ec))
    throw IoError("NBRDF weights file " + quoted(h5) + " needs its architecture file " + quoted(json) +
                  " beside it; it is missing (copy NAME.json along with NAME.h5)");
  // Both files are read whole (the published networks are a few KB) through the regular-file
  // check; the .h5 is parsed in memory.
  const std::string json_text = read_regular_file(json.u8string(), kMaxNbrdfFileBytes);
  const std::string h5_bytes = read_regular_file(h5_path, kMaxNbrdfFileBytes);
  return from_bytes(h5_bytes, json_text, h5.u8string(), json.u8string());
}

NbrdfNetwork NbrdfNetwork::from_bytes(const std::string& h5_bytes, const std::string& json_text,
                                      const std::string& h5_name, const std::string& json_name) {
  const fs::path json = fs::u8path(json_name);
  long long input_dim = 0;
  const std::vector<DenseSpec> dense = parse_architecture(json_text, json_name, input_dim);

  const std::string where = "NBRDF weights file '" + h5_name + "'";
  Dataset kernel[3], bias[3];
  // brdfmix's own reader of the HDF5 subset these files use (nbrdf_hdf5.h), on the bytes in memory:
  // it opens no file, follows no link out of the file, and refuses what it does not know.
  const Hdf5Subset file(h5_bytes, where);
  for (int l = 0; l < 3; ++l) {
    const std::string group = dense[std::size_t(l)].name + "/" + dense[std::size_t(l)].name + "/";
    kernel[l].info = file.find_dataset(group + "kernel:0");
    bias[l].info = file.find_dataset(group + "bias:0");
  }
  // Shapes against the .json before reading any value: a mismatched pair is the likelier mistake.
  long long fan_in = input_dim;
  for (int l = 0; l < 3; ++l) {
    const long long units = dense[std::size_t(l)].units;
    const std::vector<uint64_t> want_k = {uint64_t(fan_in), uint64_t(units)}, want_b = {uint64_t(units)};
    if (kernel[l].info.dims != want_k || bias[l].info.dims != want_b)
      throw FormatError(where + " does not match " + quoted(json) + ": " + dense[std::size_t(l)].name +
                        " should have kernel " + shape_text(want_k) + " and bias " + shape_text(want_b) + " (input " +
                        std::to_string(fan_in) + ", " + std::to_string(units) + " units), the .h5 holds " +
                        shape_text(kernel[l].info.dims) + " and " + shape_text(bias[l].info.dims));
    fan_in = units;
  }
  if (input_dim != kInputs || dense[0].units != kHidden || dense[1].units != kHidden || dense[2].units != kOutputs)
    throw FormatError(where + " is a " + std::to_string(input_dim) + "-" + std::to_string(dense[0].units) + "-" +
                      std::to_string(dense[1].units) + "-" + std::to_string(dense[2].units) +
                      " network; brdfmix reads the published 6-21-21-3 NBRDF networks");
  for (int l = 0; l < 3; ++l)
    for (Dataset* d : {&kernel[l], &bias[l]}) {
      d->values = file.read_values(d->info);
      check_finite(*d, where);
    }
  auto matrix = [](const Dataset& d) {
    return Matrix(
        Eigen::Map<const Matrix>(d.values.data(), Eigen::Index(d.info.dims[0]), Eigen::Index(d.info.dims[1])));
  };
  auto vector = [](const Dataset& d) {
    return Vector(Eigen::Map<const Vector>(d.values.data(), Eigen::Index(d.info.dims[0])));
  };
  return NbrdfNetwork(matrix(kernel[0]), vector(bias[0]), matrix(kernel[1]), vector(bias[1]), matrix(kernel[2]),
                      vector(bias[2]));
}

void NbrdfNetwork::forward(const Eigen::Ref<const Inputs>& X, Outputs& Y) const {
  const std::size_t n = std::size_t(X.rows());
  std::vector<float> x(n * kInputs), y(n * kOutputs);
  for (std::size_t r = 0; r < n; ++r)
    for (int i = 0; i < kInputs; ++i) x[i * n + r] = X(Eigen::Index(r), i);
  active_forward()(layers_of(*this), x.data(), n, n, y.data(), n);
  Y.resize(X.rows(), kOutputs);
  for (std::size_t r = 0; r < n; ++r)
    for (int c = 0; c < kOutputs; ++c) Y(Eigen::Index(r), c) = y[c * n + r];
}

NbrdfEvaluation NbrdfNetwork::evaluate(const std::vector<double>& theta_h, const std::vector<double>& theta_d,
                                       const std::vector<double>& phi_d) const {
  const std::size_t n = theta_h.size();
  if (theta_d.size() != n || phi_d.size() != n)
    throw InvalidArgument("NbrdfNetwork::evaluate: theta_h, theta_d and phi_d must have the same length (got " +
                          std::to_string(n) + ", " + std::to_string(theta_d.size()) + ", " +
                          std::to_string(phi_d.size()) + ")");
  NbrdfEvaluation out;
  out.rgb.assign(n * 3, 0.0f);
  out.valid.assign(n, 1);
  const ForwardFn forward = active_forward();
  const NbrdfLayers layers = layers_of(*this);
  std::atomic<std::size_t> clamped{0};
  parallel_for(
      n,
      [&](std::size_t begin, std::size_t end) {
        Workspace ws;
        std::size_t local = 0;
        for (std::size_t b = begin; b < end; b += kBatch) {
          const std::size_t rows = std::min(kBatch, end - b);
          for (std::size_t r = 0; r < rows; ++r)
            input_column(theta_h[b + r], theta_d[b + r], phi_d[b + r], &ws.x[r], kBatch);
          forward(layers, ws.x.data(), kBatch, rows, ws.y.data(), kBatch);
          for (std::size_t r = 0; r < rows; ++r) {
            float* rgb = &out.rgb[(b + r) * 3];
            if (!finish_sample(&ws.y[r], kBatch, rgb, 1, local)) {
              out.valid[b + r] = 0;
              rgb[0] = rgb[1] = rgb[2] = std::numeric_limits<float>::quiet_NaN();
            }
          }
        }
        clamped += local;
      },
      kBatch);
  out.clamped = clamped;
  return out;
}

NbrdfTable NbrdfNetwork::tabulate() const {
  const GridInputs& grid = grid_inputs();
  const ForwardFn forward = active_forward();
  const NbrdfLayers layers = layers_of(*this);
  NbrdfTable out;
  TabularBrdf& t = out.table;
  std::atomic<std::size_t> clamped{0};
  parallel_for(
      merl::kSamples,
      [&](std::size_t begin, std::size_t end) {
        std::size_t local = 0;
        Workspace ws;
        // The outputs go straight into the channel-major table. (Folding theta_h's three inputs,
        // constant over 16,200 consecutive samples, into the first bias saved 13% of the AVX2
        // kernel's time, but rounds differently from evaluate() and the slice plane, which then
        // no longer equal the table at bin angles; they do, bit for bit, this way.)
        for (std::size_t b = begin; b < end; b += kBatch) {
          const std::size_t rows = std::min(kBatch, end - b);
          grid.fill_range(b, rows, ws.x.data(), kBatch);
          forward(layers, ws.x.data(), kBatch, rows, &t.values[b], merl::kSamples);
          for (std::size_t r = b; r < b + rows; ++r)
            t.valid[r] = finish_sample(&t.values[r], merl::kSamples, &t.values[r], merl::kSamples, local);
        }
        clamped += local;
      },
      kBatch);
  out.clamped = clamped;
  return out;
}

NbrdfPlane NbrdfNetwork::tabulate_slice_plane() const {
  const GridInputs& grid = grid_inputs();
  constexpr std::size_t n = std::size_t(merl::kThetaD) * merl::kThetaH;  // pixel = td * 90 + th
  std::vector<float> x(n * kInputs), y(n * kOutputs);
  for (int td = 0; td < merl::kThetaD; ++td)
    for (int th = 0; th < merl::kThetaH; ++th)
      grid.fill(merl::sample_index(th, td, SlicePlane::kPhiDBin), &x[std::size_t(td) * merl::kThetaH + th], n);
  // 8,100 rows: about a millisecond, not worth starting threads for.
  active_forward()(layers_of(*this), x.data(), n, n, y.data(), n);
  NbrdfPlane out;
  for (std::size_t px = 0; px < n; ++px)
    out.plane.valid[px] = finish_sample(&y[px], n, &out.plane.rgb[px * 3], 1, out.clamped);
  return out;
}

// -----------------------------------------------------------------------------------------------

NbrdfMaterial::NbrdfMaterial(std::string name, std::string h5_path, NbrdfNetwork network)
    : name_(std::move(name)), h5_path_(std::move(h5_path)), network_(std::move(network)) {}

TabularBrdf NbrdfMaterial::table() const { return network_.tabulate().table; }

SlicePlane NbrdfMaterial::slice_plane() const { return network_.tabulate_slice_plane().plane; }

MaterialPtr open_nbrdf_material(const std::string& h5_path) {
  NbrdfNetwork network = NbrdfNetwork::load(h5_path);
  return std::make_shared<NbrdfMaterial>(fs::u8path(h5_path).stem().u8string(), h5_path, std::move(network));
}

}  // namespace brdfmix
