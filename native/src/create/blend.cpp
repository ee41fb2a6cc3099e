#include "brdfmix/create/blend.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {

void check_blend_weights(const std::vector<double>& weights) {
  if (weights.empty()) throw InvalidArgument("a blend needs at least one table and weight, got none");
  double sum = 0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (!std::isfinite(weights[i]) || weights[i] < 0)
      throw InvalidArgument("blend weight " + std::to_string(i) + " is " + std::to_string(weights[i]) +
                            "; weights must be finite and >= 0");
    sum += weights[i];
  }
  if (std::abs(sum - 1.0) > 1e-6)
    throw InvalidArgument("blend weights sum to " + std::to_string(sum) + "; they must sum to 1 (normalise them)");
}

void blend_tables(const std::vector<const float*>& values, const std::vector<const uint8_t*>& valid,
                  const std::vector<double>& weights, float* out_values, uint8_t* out_valid) {
  check_blend_weights(weights);
  if (values.size() != weights.size() || valid.size() != weights.size())
    throw InvalidArgument("blend_tables: " + std::to_string(values.size()) + " tables, " +
                          std::to_string(valid.size()) + " masks and " + std::to_string(weights.size()) +
                          " weights; they must match");
  const std::size_t K = weights.size();
  std::vector<float> w(K);
  for (std::size_t k = 0; k < K; ++k) w[k] = float(weights[k]);
  constexpr std::size_t S = merl::kSamples;
  // Blocks of samples small enough that the output stays in cache while the K inputs stream by:
  // the loop is bound by reading K tables once and writing one.
  constexpr std::size_t kBlock = 4096;
  const std::size_t blocks = (S + kBlock - 1) / kBlock;
  parallel_for(
      blocks,
      [&](std::size_t b0, std::size_t b1) {
        for (std::size_t b = b0; b < b1; ++b) {
          const std::size_t s0 = b * kBlock, s1 = std::min(S, s0 + kBlock), n = s1 - s0;
          uint8_t* ov = out_valid + s0;
          for (std::size_t i = 0; i < n; ++i) ov[i] = valid[0][s0 + i] != 0;
          for (std::size_t k = 1; k < K; ++k) {
            const uint8_t* m = valid[k] + s0;
            for (std::size_t i = 0; i < n; ++i) ov[i] = uint8_t(ov[i] & (m[i] != 0));
          }
          for (int c = 0; c < 3; ++c) {
            const std::size_t off = std::size_t(c) * S + s0;
            float* o = out_values + off;
            const float* v0 = values[0] + off;
            const float w0 = w[0];
            for (std::size_t i = 0; i < n; ++i) o[i] = w0 * v0[i];
            for (std::size_t k = 1; k < K; ++k) {
              const float* v = values[k] + off;
              const float wk = w[k];
              for (std::size_t i = 0; i < n; ++i) o[i] += wk * v[i];
            }
            for (std::size_t i = 0; i < n; ++i)
              if (!ov[i]) o[i] = 0.0f;
          }
        }
      },
      1);
}

TabularBrdf blend_tables(const std::vector<const TabularBrdf*>& tables, const std::vector<double>& weights) {
  std::vector<const float*> v;
  std::vector<const uint8_t*> m;
  for (std::size_t k = 0; k < tables.size(); ++k) {
    if (!tables[k]) throw InvalidArgument("blend_tables: table " + std::to_string(k) + " is null");
    v.push_back(tables[k]->values.data());
    m.push_back(tables[k]->valid.data());
  }
  TabularBrdf out;
  blend_tables(v, m, weights, out.values.data(), out.valid.data());
  return out;
}

}  // namespace brdfmix
