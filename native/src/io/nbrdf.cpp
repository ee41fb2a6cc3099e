#include "brdfmix/io/nbrdf.h"

#include <hdf5.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"
#include "brdfmix/base/regular_file.h"
#include "brdfmix/brdf/merl_grid.h"
#include "brdfmix/io/nbrdf_kernel.h"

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

// HDF5 is not built thread-safe on every platform, and its error-printing switch is global.
std::mutex& hdf5_mutex() {
  static std::mutex m;
  return m;
}

// Silences HDF5's default error-stack printing for the lifetime of the guard.
class Hdf5Quiet {
 public:
  Hdf5Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Hdf5Quiet() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  Hdf5Quiet(const Hdf5Quiet&) = delete;
  Hdf5Quiet& operator=(const Hdf5Quiet&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Owns an HDF5 identifier.
class Hid {
 public:
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Hid() {
    if (id_ >= 0) close_(id_);
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// The innermost HDF5 error description (e.g. "truncated file: eof = 9000, ..."), for messages.
std::string hdf5_error_text() {
  std::string text;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_DOWNWARD,
      [](unsigned, const H5E_error2_t* e, void* out) -> herr_t {
        if (e && e->desc && *e->desc) *static_cast<std::string*>(out) = e->desc;
        return 0;
      },
      &text);
  return text.empty() ? "" : " (HDF5: " + text + ")";
}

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
      DenseSpec spec{c.at("name").get<std::string>(), c.at("units").get<long long>()};
      if (spec.name.empty() || spec.name.find('/') != std::string::npos)
        throw FormatError(where + ": layer " + std::to_string(l + 1) + " has an unusable name '" + spec.name + "'");
      if (l == 0) {
        const nlohmann::json& shape = c.at("batch_input_shape");
        if (!shape.is_array() || shape.size() != 2 || !shape.at(1).is_number_integer())
          throw FormatError(where + ": the first layer's batch_input_shape must be [null, 6]");
        input_dim = shape.at(1).get<long long>();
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

// A float dataset's shape and values (C order).
struct Dataset {
  std::vector<hsize_t> dims;
  std::vector<float> values;
};

// A dataset's values must be in the file itself: no external storage (raw data in other files),
// no virtual dataset (a view of datasets in other files), no filter HDF5 would load as a plugin
// (a shared library found on a search path). Checked before any value or shape is read.
void check_storage(hid_t ds, const std::string& path, const std::string& where) {
  Hid dcpl(H5Dget_create_plist(ds), H5Pclose);
  if (!dcpl.ok()) throw FormatError(where + ": cannot read the storage of dataset '" + path + "'" + hdf5_error_text());
  const H5D_layout_t layout = H5Pget_layout(dcpl.get());
  if (layout == H5D_VIRTUAL)
    throw FormatError(
        where + ": dataset '" + path +
        "' is a virtual dataset (its values live in other files); brdfmix reads only values stored in the file");
  if (layout != H5D_CONTIGUOUS && layout != H5D_COMPACT && layout != H5D_CHUNKED)
    throw FormatError(where + ": dataset '" + path + "' has an unknown storage layout (" + std::to_string(int(layout)) +
                      ")");
  const int external = H5Pget_external_count(dcpl.get());
  if (external != 0)
    throw FormatError(where + ": dataset '" + path + "' uses external storage (" +
                      (external < 0 ? std::string("unreadable") : std::to_string(external) + " other file(s)") +
                      "); brdfmix reads only values stored in the file");
  const int filters = H5Pget_nfilters(dcpl.get());
  if (filters < 0) throw FormatError(where + ": cannot read the filters of dataset '" + path + "'" + hdf5_error_text());
  for (int f = 0; f < filters; ++f) {
    unsigned flags = 0, config = 0;
    std::size_t n_values = 0;
    char name[64] = {0};
    const H5Z_filter_t id =
        H5Pget_filter2(dcpl.get(), unsigned(f), &flags, &n_values, nullptr, sizeof name, name, &config);
    const bool builtin = id == H5Z_FILTER_DEFLATE || id == H5Z_FILTER_SHUFFLE || id == H5Z_FILTER_FLETCHER32 ||
                         id == H5Z_FILTER_NBIT || id == H5Z_FILTER_SCALEOFFSET;
    if (!builtin)
      throw FormatError(where + ": dataset '" + path + "' uses HDF5 filter " + std::to_string(int(id)) + " ('" +
                        std::string(name) + "'), which is not built into HDF5; brdfmix loads no filter plugins");
  }
}

// External links are never followed: HDF5 calls this before opening the target file.
herr_t refuse_external_link(const char*, const char*, const char*, const char*, unsigned*, hid_t, void*) { return -1; }

// The HDF5 signature at offset 0, 512, 1024, 2048, ... (where HDF5 looks for a superblock).
bool has_hdf5_signature(const std::string& bytes) {
  static const char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  for (std::size_t at = 0; at + 8 <= bytes.size(); at = at ? at * 2 : 512)
    if (std::memcmp(bytes.data() + at, kSignature, 8) == 0) return true;
  return false;
}

// Opens `path` in `file`, checking each link: a missing one is reported as missing, and every
// component must be a hard link (soft and external links could lead anywhere: refused).
Dataset read_dataset(hid_t file, hid_t dapl, const std::string& path, const std::string& where) {
  std::size_t pos = 0;
  while (true) {
    pos = path.find('/', pos + 1);
    const std::string prefix = path.substr(0, pos);
    const htri_t exists = H5Lexists(file, prefix.c_str(), dapl);
    if (exists < 0) throw FormatError(where + " is corrupt: cannot look up '" + prefix + "'" + hdf5_error_text());
    if (exists == 0)
      throw FormatError(where + " has no dataset '" + path +
                        "' (a weights file holds dense_N/dense_N/kernel:0 and bias:0 for each Dense layer)");
    H5L_info_t info;
    if (H5Lget_info(file, prefix.c_str(), &info, dapl) < 0)
      throw FormatError(where + " is corrupt: cannot look up '" + prefix + "'" + hdf5_error_text());
    if (info.type != H5L_TYPE_HARD)
      throw FormatError(where + ": '" + prefix + "' is " +
                        (info.type == H5L_TYPE_SOFT       ? "a soft link"
                         : info.type == H5L_TYPE_EXTERNAL ? "an external link"
                                                          : "a user-defined link") +
                        "; brdfmix reads only datasets stored in the file itself (hard links)");
    if (pos == std::string::npos) break;
  }
  Hid ds(H5Dopen2(file, path.c_str(), dapl), H5Dclose);
  if (!ds.ok()) throw FormatError(where + ": '" + path + "' is not a readable dataset" + hdf5_error_text());
  check_storage(ds.get(), path, where);
  Hid type(H5Dget_type(ds.get()), H5Tclose);
  if (!type.ok() || H5Tget_class(type.get()) != H5T_FLOAT)
    throw FormatError(where + ": dataset '" + path + "' is not floating point");
  Hid space(H5Dget_space(ds.get()), H5Sclose);
  const int rank = space.ok() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 0 || rank > 8) throw FormatError(where + ": dataset '" + path + "' has an unreadable shape");
  Dataset out;
  out.dims.resize(std::size_t(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), out.dims.data(), nullptr) < 0)
    throw FormatError(where + ": dataset '" + path + "' has an unreadable shape");
  return out;
}

void read_values(hid_t file, hid_t dapl, const std::string& path, const std::string& where, Dataset& d) {
  std::size_t n = 1;
  for (hsize_t v : d.dims) n *= std::size_t(v);
  d.values.assign(n, 0.0f);
  Hid ds(H5Dopen2(file, path.c_str(), dapl), H5Dclose);
  if (!ds.ok() || H5Dread(ds.get(), H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, d.values.data()) < 0)
    throw FormatError(where + " is truncated or corrupt: cannot read dataset '" + path + "'" + hdf5_error_text());
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(d.values[i]))
      throw FormatError(where + ": dataset '" + path + "' holds a non-finite weight (" + std::to_string(d.values[i]) +
                        " at flat index " + std::to_string(i) + ")");
}

std::string shape_text(const std::vector<hsize_t>& dims) {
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
  // check, and HDF5 parses the bytes in memory: it opens no file by name, this one included.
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
  std::string kernel_path[3], bias_path[3];
  {
    std::lock_guard<std::mutex> lock(hdf5_mutex());
    Hdf5Quiet quiet;
    if (!has_hdf5_signature(h5_bytes))
      throw FormatError(where + " is not an HDF5 file (no HDF5 signature: another format, or cut short)");
    // The core driver over a copy of the bytes, no backing store. Every link lookup and dataset
    // open below goes through `dapl`, whose external-link callback refuses to open the target.
    Hid fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    Hid dapl(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose);
    if (!fapl.ok() || !dapl.ok() || H5Pset_fapl_core(fapl.get(), 1 << 16, 0) < 0 ||
        H5Pset_file_image(fapl.get(), const_cast<char*>(h5_bytes.data()), h5_bytes.size()) < 0 ||
        H5Pset_elink_cb(dapl.get(), refuse_external_link, nullptr) < 0)
      throw IoError(where + ": cannot set up HDF5 to read it" + hdf5_error_text());
    // A name no file has: with a file image, the core driver never opens it.
    static std::atomic<unsigned long> image_counter{0};
    const std::string image_name = "brdfmix-nbrdf-image-" + std::to_string(image_counter++);
    Hid file(H5Fopen(image_name.c_str(), H5F_ACC_RDONLY, fapl.get()), H5Fclose);
    if (!file.ok())
      throw FormatError(where + " is a truncated or corrupt HDF5 file" + hdf5_error_text() + "; download it again");
    for (int l = 0; l < 3; ++l) {
      const std::string group = dense[std::size_t(l)].name + "/" + dense[std::size_t(l)].name + "/";
      kernel_path[l] = group + "kernel:0";
      bias_path[l] = group + "bias:0";
      kernel[l] = read_dataset(file.get(), dapl.get(), kernel_path[l], where);
      bias[l] = read_dataset(file.get(), dapl.get(), bias_path[l], where);
    }
    // Shapes against the .json before reading any value: a mismatched pair is the likelier mistake.
    long long fan_in = input_dim;
    for (int l = 0; l < 3; ++l) {
      const long long units = dense[std::size_t(l)].units;
      const std::vector<hsize_t> want_k = {hsize_t(fan_in), hsize_t(units)}, want_b = {hsize_t(units)};
      if (kernel[l].dims != want_k || bias[l].dims != want_b)
        throw FormatError(where + " does not match " + quoted(json) + ": " + dense[std::size_t(l)].name +
                          " should have kernel " + shape_text(want_k) + " and bias " + shape_text(want_b) + " (input " +
                          std::to_string(fan_in) + ", " + std::to_string(units) + " units), the .h5 holds " +
                          shape_text(kernel[l].dims) + " and " + shape_text(bias[l].dims));
      fan_in = units;
    }
    if (input_dim != kInputs || dense[0].units != kHidden || dense[1].units != kHidden || dense[2].units != kOutputs)
      throw FormatError(where + " is a " + std::to_string(input_dim) + "-" + std::to_string(dense[0].units) + "-" +
                        std::to_string(dense[1].units) + "-" + std::to_string(dense[2].units) +
                        " network; brdfmix reads the published 6-21-21-3 NBRDF networks");
    for (int l = 0; l < 3; ++l) {
      read_values(file.get(), dapl.get(), kernel_path[l], where, kernel[l]);
      read_values(file.get(), dapl.get(), bias_path[l], where, bias[l]);
    }
  }
  auto matrix = [](const Dataset& d) {
    return Matrix(Eigen::Map<const Matrix>(d.values.data(), Eigen::Index(d.dims[0]), Eigen::Index(d.dims[1])));
  };
  auto vector = [](const Dataset& d) {
    return Vector(Eigen::Map<const Vector>(d.values.data(), Eigen::Index(d.dims[0])));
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
