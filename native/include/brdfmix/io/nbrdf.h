#pragma once
// Neural-BRDF networks as published by Sztrajman et al. 2021 (../shared/data/README.md): NAME.h5
// (Keras 2.2 weights) + NAME.json (architecture). 6 -> 21 (ReLU) -> 21 (ReLU) -> 3 (linear), then
// exp(x) - 1, on Rusinkiewicz inputs (sin th, 0, cos th, sin td cos pd, sin td sin pd, cos td).
//
// Negative outputs. The network is a fit: exp(x) - 1 dips below 0 where the measured value is
// near 0. Over the full MERL grid of the 100 MERL networks, 3.95% of the samples have a negative
// channel; most are tiny, the worst reach -0.99 (pink-plastic, grazing bins the measurement barely
// covers); on the phi_d = 90 deg plane 0.97% do, down to -0.39. A measured BRDF value cannot be
// negative, so such an output is the network's error, and every BRDF value produced here is
// max(output, 0); the number of clamped samples is reported (NbrdfTable::clamped). A sample
// whose output is not finite (NaN / inf in any channel) is invalid (mask 0, values 0 in tables).
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "brdfmix/brdf/tabular_brdf.h"
#include "brdfmix/io/material.h"
#include "brdfmix/slices/image_slice.h"

namespace brdfmix {

/// The largest .h5 or .json NBRDF file read (the published 6-21-21-3 networks take about 10 KB).
constexpr std::size_t kMaxNbrdfFileBytes = std::size_t(16) << 20;

/// BRDF values at a list of angle triples (NbrdfNetwork::evaluate).
struct NbrdfEvaluation {
  std::vector<float> rgb;      ///< #N * 3, row-major (sample, channel); max(output, 0), NaN where invalid
  std::vector<uint8_t> valid;  ///< #N, 0 where an output channel is not finite
  std::size_t clamped = 0;     ///< valid samples with at least one channel raised from < 0 to 0
};

/// A tabulation on the MERL grid (NbrdfNetwork::tabulate).
struct NbrdfTable {
  TabularBrdf table;
  std::size_t clamped = 0;  ///< valid samples with at least one channel raised from < 0 to 0
};

/// The phi_d = 90 deg plane (NbrdfNetwork::tabulate_slice_plane).
struct NbrdfPlane {
  SlicePlane plane;
  std::size_t clamped = 0;
};

/// One network: weights in float32, forward pass by the kernel of nbrdf_kernel.h (AVX2 + FMA
/// where the CPU has it, else portable; BRDFMIX_SIMD=off forces portable) spread over threads with
/// parallel_for. Immutable after construction; safe to share across threads. The two kernels round
/// differently (FMA, summation order, expm1), so results differ between them within float32
/// rounding (bound in nbrdf_kernel_test.cpp); each is deterministic.
class NbrdfNetwork {
 public:
  static constexpr int kInputs = 6, kHidden = 21, kOutputs = 3;
  /// Samples per input batch of evaluate() (6 x 4096 floats of feature-major inputs, in L2 cache)
  /// and the smallest chunk a thread gets.
  static constexpr std::size_t kBatch = 4096;

  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  using Vector = Eigen::Matrix<float, 1, Eigen::Dynamic>;
  using Inputs = Eigen::Matrix<float, Eigen::Dynamic, kInputs, Eigen::RowMajor>;
  using Outputs = Eigen::Matrix<float, Eigen::Dynamic, kOutputs, Eigen::RowMajor>;

  /// @param[in] W1  6 by 21 kernel of dense_1 (input-major: y = x * W1 + b1)
  /// @param[in] b1  21 bias of dense_1
  /// @param[in] W2  21 by 21 kernel of dense_2
  /// @param[in] b2  21 bias of dense_2
  /// @param[in] W3  21 by 3 kernel of dense_3
  /// @param[in] b3  3 bias of dense_3
  /// Throws InvalidArgument for other shapes or non-finite weights.
  NbrdfNetwork(Matrix W1, Vector b1, Matrix W2, Vector b2, Matrix W3, Vector b3);

  /// Reads NAME.h5 and the NAME.json beside it (NAME = h5_path without its extension; the path is
  /// UTF-8 / raw bytes, spaces allowed). Throws IoError when either file is missing or unreadable,
  /// FormatError (naming the file) for: not an HDF5 file, a truncated or corrupt HDF5 file, a
  /// missing dataset, wrong dataset shapes, non-finite weights, unparsable JSON, a JSON that is not
  /// the published architecture, and a JSON whose units disagree with the .h5 shapes.
  /// Only regular files are read (FIFOs, devices refused: IoError), each at most
  /// kMaxNbrdfFileBytes, and the .h5 by brdfmix's own reader of the HDF5 subset the published
  /// files use (nbrdf_hdf5.h): external links, soft links, external storage, virtual datasets,
  /// filters and every other HDF5 feature are refused (FormatError naming the file and the
  /// dataset or structure), so no other file is ever opened.
  static NbrdfNetwork load(const std::string& h5_path);

  /// load() on bytes already in memory: h5_bytes is the .h5 file's content, json_text the
  /// .json's; the two names only name them in errors (the fuzz harness calls this).
  static NbrdfNetwork from_bytes(const std::string& h5_bytes, const std::string& json_text, const std::string& h5_name,
                                 const std::string& json_name);

  const Matrix& W1() const { return W1_; }
  const Vector& b1() const { return b1_; }
  const Matrix& W2() const { return W2_; }
  const Vector& b2() const { return b2_; }
  const Matrix& W3() const { return W3_; }
  const Vector& b3() const { return b3_; }

  /// The raw network output exp(x) - 1, unclamped (may be negative or non-finite), single thread.
  /// @param[in]  X  #B by 6 network inputs
  /// @param[out] Y  #B by 3 outputs (resized)
  void forward(const Eigen::Ref<const Inputs>& X, Outputs& Y) const;

  /// BRDF values at angle triples (radians), computed in parallel. theta_h, theta_d in [0, pi/2],
  /// phi_d any (the network is evaluated as given; it is not folded).
  /// @param[in] theta_h  #N half-vector elevations
  /// @param[in] theta_d  #N difference-vector elevations
  /// @param[in] phi_d    #N difference-vector azimuths
  /// Throws InvalidArgument when the three lengths differ.
  NbrdfEvaluation evaluate(const std::vector<double>& theta_h, const std::vector<double>& theta_d,
                           const std::vector<double>& phi_d) const;

  /// The full MERL grid (bin starts, merl_grid.h), in parallel; the grid inputs are computed once
  /// per process and shared by every network.
  NbrdfTable tabulate() const;

  /// Only phi_d bin 90 (8,100 samples), the plane image slices need.
  NbrdfPlane tabulate_slice_plane() const;

 private:
  Matrix W1_, W2_, W3_;
  Vector b1_, b2_, b3_;
};

/// The Material of one network. kind() "nbrdf", name() the file stem, source() the .h5 path.
class NbrdfMaterial : public Material {
 public:
  NbrdfMaterial(std::string name, std::string h5_path, NbrdfNetwork network);
  const std::string& name() const override { return name_; }
  std::string source() const override { return h5_path_; }
  std::string kind() const override { return "nbrdf"; }
  /// Tabulates the full grid on each call (about 1.5 M forward passes).
  TabularBrdf table() const override;
  /// Evaluates only the 8,100 samples of phi_d bin 90.
  SlicePlane slice_plane() const override;
  const NbrdfNetwork& network() const { return network_; }

 private:
  std::string name_, h5_path_;
  NbrdfNetwork network_;
};

/// The Material for NAME.h5 (NAME.json beside it). Throws IoError / FormatError naming the file
/// (missing or mismatched .json, wrong layer shapes, non-finite weights); see NbrdfNetwork::load.
MaterialPtr open_nbrdf_material(const std::string& h5_path);

}  // namespace brdfmix
