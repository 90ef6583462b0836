// The inference side of model/layers.h: the same blocks in Eigen, on weights found in a
// checkpoint by module path. The blocks point into the checkpoint's arrays (which must outlive
// them: net::Network owns both) instead of copying 20 MB. Inputs are batches of row vectors,
// (B, features), row-major. Evaluation mode only (dropout is the identity), as synthesis runs.
#ifndef IMOS_NET_LAYERS_H_
#define IMOS_NET_LAYERS_H_

#include <string>

#include "math/types.h"
#include "net/checkpoint.h"

namespace imos::net {

/// y = x W^T + b; W (out,in) as libtorch stores it.
struct Linear {
  Linear() = default;
  Linear(const Checkpoint& c, const std::string& name, int in, int out, bool bias = true);
  RowMatrixXf forward(const RowMatrixXf& x) const;
  bool empty() const { return weight == nullptr; }

  const float* weight = nullptr;  // (out,in)
  const float* bias = nullptr;    // (out) or none
  int in = 0, out = 0;
};

/// Normalises each row over its n features (biased variance), then scales and shifts.
/// `shape`: the libtorch normalized_shape ({n}, or {16,6} for the attention's whole slab).
struct LayerNorm {
  LayerNorm() = default;
  LayerNorm(const Checkpoint& c, const std::string& name, const std::vector<int64_t>& shape, float eps = 1e-5f);
  RowMatrixXf forward(const RowMatrixXf& x) const;

  const float* gamma = nullptr;  // (n)
  const float* beta = nullptr;   // (n)
  int n = 0;
  float eps = 1e-5f;
};

/// model::ResBlock: skip + LayerNorm(fc2(LeakyReLU(LayerNorm(fc1 x)))), LeakyReLU when final_nl.
struct ResBlock {
  ResBlock() = default;
  ResBlock(const Checkpoint& c, const std::string& name, int in, int out, int hidden, bool final_nl = true);
  RowMatrixXf forward(const RowMatrixXf& x) const;

  Linear fc1, fc2, skip;  // skip empty: identity (in == out)
  LayerNorm norm1, norm2;
  bool final_nl = true;
};

/// model::JointAttention over the 16 body joints of a frame: x (B, 16*6) -> (B, 16*6).
struct JointAttention {
  JointAttention() = default;
  JointAttention(const Checkpoint& c, const std::string& name, int layers, int heads, int dk);
  RowMatrixXf forward(const RowMatrixXf& x) const;

  static constexpr int kTokens = 16, kDim = 6;
  int heads = 0, dk = 0;
  const float* pe = nullptr;  // (16,6) the joint-index encoding
  std::vector<Linear> q, k, v, o;
  std::vector<LayerNorm> norm;
};

/// LeakyReLU with slope 0.2 (every block of the reference).
RowMatrixXf leaky_relu(const RowMatrixXf& x);
/// Columns concatenated: [a | b | ...], all with the same number of rows.
RowMatrixXf hcat(std::initializer_list<const RowMatrixXf*> parts);
/// Each 6-column group of x (B, 6n) replaced by the nearest valid 6D rotation (Gram-Schmidt on
/// its two rows, as model::matrix_from_rot6d).
RowMatrixXf project_rot6d(const RowMatrixXf& x);

}  // namespace imos::net

#endif  // IMOS_NET_LAYERS_H_
