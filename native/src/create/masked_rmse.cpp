#include "brdfmix/create/masked_rmse.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <string>

#include "brdfmix/base/error.h"
#include "brdfmix/base/parallel.h"

namespace brdfmix {
namespace {

constexpr std::size_t S = merl::kSamples;
// Fixed blocks, summed in block order: the result does not depend on the number of threads.
constexpr std::size_t kBlock = 16384;
constexpr std::size_t kBlocks = (S + kBlock - 1) / kBlock;

double deg(double r) { return r * 180.0 / merl::kPi; }

}  // namespace

MaskedRmse::MaskedRmse(double max_theta_io_deg, double retro_deg, double max_theta_d_deg) : mask_(S, 0) {
  for (int i = 0; i < merl::kThetaH; ++i) {
    const double th = merl::theta_h_of_bin(i);
    for (int j = 0; j < merl::kThetaD; ++j) {
      const double td = merl::theta_d_of_bin(j);
      for (int k = 0; k < merl::kPhiD; ++k) {
        double wi[3], wo[3];
        merl::directions_from_half_diff(th, 0.0, td, merl::phi_d_of_bin(k), wi, wo);
        const double ti = deg(std::acos(std::clamp(wi[2], -1.0, 1.0)));
        const double to = deg(std::acos(std::clamp(wo[2], -1.0, 1.0)));
        const double dot = wi[0] * wo[0] + wi[1] * wo[1] + wi[2] * wo[2];
        const double between = deg(std::acos(std::clamp(dot, -1.0, 1.0)));
        const bool keep =
            ti <= max_theta_io_deg && to <= max_theta_io_deg && between >= retro_deg && deg(td) <= max_theta_d_deg;
        mask_[merl::sample_index(i, j, k)] = keep;
        count_ += keep;
      }
    }
  }
}

std::array<double, 3> MaskedRmse::per_channel(const float* a_values, const uint8_t* a_valid, const float* b_values,
                                              const uint8_t* b_valid) const {
  std::vector<std::array<double, 4>> partial(kBlocks);  // 3 sums of squares + count
  parallel_for(
      kBlocks,
      [&](std::size_t b0, std::size_t b1) {
        for (std::size_t b = b0; b < b1; ++b) {
          const std::size_t s0 = b * kBlock, s1 = std::min(S, s0 + kBlock);
          std::array<double, 4> acc{0, 0, 0, 0};
          for (std::size_t s = s0; s < s1; ++s) {
            if (!mask_[s] || !a_valid[s] || !b_valid[s]) continue;
            acc[3] += 1;
            for (int c = 0; c < 3; ++c) {
              const double d = double(a_values[c * S + s]) - double(b_values[c * S + s]);
              acc[c] += d * d;
            }
          }
          partial[b] = acc;
        }
      },
      1);
  std::array<double, 4> total{0, 0, 0, 0};
  for (const auto& p : partial)
    for (int c = 0; c < 4; ++c) total[c] += p[c];
  if (total[3] == 0)
    throw InvalidArgument("masked RMSE: no sample is valid in both tables inside the measure's angular domain");
  return {std::sqrt(total[0] / total[3]), std::sqrt(total[1] / total[3]), std::sqrt(total[2] / total[3])};
}

double MaskedRmse::rmse(const float* a_values, const uint8_t* a_valid, const float* b_values,
                        const uint8_t* b_valid) const {
  const auto r = per_channel(a_values, a_valid, b_values, b_valid);
  return (r[0] + r[1] + r[2]) / 3.0;
}

double MaskedRmse::rmse(const TabularBrdf& a, const TabularBrdf& b) const {
  return rmse(a.values.data(), a.valid.data(), b.values.data(), b.valid.data());
}

CenteredGram MaskedRmse::gram(const std::vector<const float*>& values, const std::vector<const uint8_t*>& valid) const {
  const std::size_t K = values.size();
  if (K == 0 || valid.size() != K)
    throw InvalidArgument("masked RMSE Gram form: need one mask per table and at least one table, got " +
                          std::to_string(K) + " tables and " + std::to_string(valid.size()) + " masks");
  struct Part {
    std::array<Eigen::MatrixXd, 3> G;
    std::size_t count = 0;
  };
  std::vector<Part> partial(kBlocks);
  parallel_for(
      kBlocks,
      [&](std::size_t b0, std::size_t b1) {
        Eigen::MatrixXd D(static_cast<Eigen::Index>(K), static_cast<Eigen::Index>(kBlock));
        std::vector<std::size_t> kept;
        kept.reserve(kBlock);
        for (std::size_t b = b0; b < b1; ++b) {
          const std::size_t s0 = b * kBlock, s1 = std::min(S, s0 + kBlock);
          kept.clear();
          for (std::size_t s = s0; s < s1; ++s) {
            bool ok = mask_[s] != 0;
            for (std::size_t k = 0; ok && k < K; ++k) ok = valid[k][s] != 0;
            if (ok) kept.push_back(s);
          }
          Part& part = partial[b];
          part.count = kept.size();
          const Eigen::Index m = Eigen::Index(kept.size());
          for (int c = 0; c < 3; ++c) {
            const std::size_t off = std::size_t(c) * S;
            for (Eigen::Index q = 0; q < m; ++q) {
              const std::size_t s = kept[std::size_t(q)];
              const double ref = values[0][off + s];
              for (std::size_t k = 0; k < K; ++k) D(Eigen::Index(k), q) = double(values[k][off + s]) - ref;
            }
            part.G[c] = D.leftCols(m) * D.leftCols(m).transpose();
          }
        }
      },
      1);
  CenteredGram g;
  for (int c = 0; c < 3; ++c) g.G[c] = Eigen::MatrixXd::Zero(Eigen::Index(K), Eigen::Index(K));
  for (const auto& p : partial) {
    g.count += p.count;
    for (int c = 0; c < 3; ++c) g.G[c] += p.G[c];
  }
  if (g.count == 0)
    throw InvalidArgument("masked RMSE Gram form: no sample is valid in all " + std::to_string(K) +
                          " tables inside the measure's angular domain");
  return g;
}

double MaskedRmse::rmse_from_gram(const CenteredGram& g, const Eigen::VectorXd& u, const Eigen::VectorXd& v) {
  const Eigen::Index K = g.G[0].rows();
  if (u.size() != K || v.size() != K)
    throw InvalidArgument("masked RMSE Gram form: weight vectors have " + std::to_string(u.size()) + " and " +
                          std::to_string(v.size()) + " entries for " + std::to_string(K) + " tables");
  if (std::abs(u.sum() - 1.0) > 1e-6 || std::abs(v.sum() - 1.0) > 1e-6)
    throw InvalidArgument("masked RMSE Gram form: blend weights must sum to 1 (got " + std::to_string(u.sum()) +
                          " and " + std::to_string(v.sum()) + ")");
  if (g.count == 0) throw InvalidArgument("masked RMSE Gram form: the Gram matrix sums over no sample");
  const Eigen::VectorXd d = u - v;
  double total = 0;
  for (int c = 0; c < 3; ++c) total += std::sqrt(std::max(0.0, d.dot(g.G[c] * d)) / double(g.count));
  return total / 3.0;
}

Eigen::VectorXd MaskedRmse::consecutive_rmse(const CenteredGram& g, const Eigen::MatrixXd& W) {
  const Eigen::Index n = W.rows();
  Eigen::VectorXd out(std::max<Eigen::Index>(0, n - 1));
  for (Eigen::Index s = 0; s + 1 < n; ++s) out[s] = rmse_from_gram(g, W.row(s).transpose(), W.row(s + 1).transpose());
  return out;
}

}  // namespace brdfmix
