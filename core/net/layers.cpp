#include "net/layers.h"

#include <cmath>

namespace imos::net {

using RowVectorMap = Eigen::Map<const Eigen::RowVectorXf>;

Linear::Linear(const Checkpoint& c, const std::string& name, int in_, int out_, bool with_bias)
    : weight(c.weight(name + ".weight", {out_, in_}).data()), in(in_), out(out_) {
  if (with_bias) bias = c.weight(name + ".bias", {out}).data();
}

RowMatrixXf Linear::forward(const RowMatrixXf& x) const {
  RowMatrixXf y = x * Eigen::Map<const RowMatrixXf>(weight, out, in).transpose();
  if (bias) y.rowwise() += RowVectorMap(bias, out);
  return y;
}

LayerNorm::LayerNorm(const Checkpoint& c, const std::string& name, const std::vector<int64_t>& shape, float eps_)
    : gamma(c.weight(name + ".weight", shape).data()), beta(c.weight(name + ".bias", shape).data()), eps(eps_) {
  n = 1;
  for (int64_t d : shape) n *= static_cast<int>(d);
}

RowMatrixXf LayerNorm::forward(const RowMatrixXf& x) const {
  const RowVectorMap g(gamma, n), b(beta, n);
  RowMatrixXf y(x.rows(), x.cols());
  for (Eigen::Index r = 0; r < x.rows(); ++r) {
    const float mean = x.row(r).mean();
    const float var = (x.row(r).array() - mean).square().mean();
    y.row(r) = ((x.row(r).array() - mean) / std::sqrt(var + eps)) * g.array() + b.array();
  }
  return y;
}

ResBlock::ResBlock(const Checkpoint& c, const std::string& name, int in, int out, int hidden, bool final_nl_)
    : fc1(c, name + ".fc1", in, hidden),
      fc2(c, name + ".fc2", hidden, out),
      norm1(c, name + ".norm1", {hidden}),
      norm2(c, name + ".norm2", {out}),
      final_nl(final_nl_) {
  if (in != out) skip = Linear(c, name + ".skip", in, out);
}

RowMatrixXf ResBlock::forward(const RowMatrixXf& x) const {
  RowMatrixXf y = norm2.forward(fc2.forward(leaky_relu(norm1.forward(fc1.forward(x)))));
  y += skip.empty() ? x : leaky_relu(skip.forward(x));
  return final_nl ? leaky_relu(y) : y;
}

JointAttention::JointAttention(const Checkpoint& c, const std::string& name, int layers, int heads_, int dk_)
    : heads(heads_), dk(dk_), pe(c.weight(name + ".pe", {kTokens, kDim}).data()) {
  for (int l = 0; l < layers; ++l) {
    const std::string n = name + ".";
    const std::string i = std::to_string(l);
    q.emplace_back(c, n + "q" + i, kDim, heads * dk, false);
    k.emplace_back(c, n + "k" + i, kDim, heads * dk, false);
    v.emplace_back(c, n + "v" + i, kDim, heads * dk, false);
    o.emplace_back(c, n + "o" + i, heads * dk, kDim, false);
    norm.emplace_back(c, n + "norm" + i, std::vector<int64_t>{kTokens, kDim}, 1e-6f);
  }
}

RowMatrixXf JointAttention::forward(const RowMatrixXf& x_in) const {
  const Eigen::Index B = x_in.rows();
  // Tokens as rows: (B*16, 6), frame b's joint j at row 16b + j.
  RowMatrixXf x = Eigen::Map<const RowMatrixXf>(x_in.data(), B * kTokens, kDim);
  const Eigen::Map<const RowMatrixXf> encoding(pe, kTokens, kDim);
  for (Eigen::Index b = 0; b < B; ++b) x.middleRows(b * kTokens, kTokens) += 1e-3f * encoding;
  const float scale = 1.f / std::sqrt(static_cast<float>(dk));
  for (size_t l = 0; l < q.size(); ++l) {
    const RowMatrixXf Q = q[l].forward(x) * scale, K = k[l].forward(x), V = v[l].forward(x);  // (B*16, heads*dk)
    RowMatrixXf ctx(B * kTokens, heads * dk);
    for (Eigen::Index b = 0; b < B; ++b)
      for (int h = 0; h < heads; ++h) {
        const auto Qh = Q.block(b * kTokens, h * dk, kTokens, dk);
        const auto Kh = K.block(b * kTokens, h * dk, kTokens, dk);
        RowMatrixXf att = Qh * Kh.transpose();  // (16,16), softmax over keys
        for (int r = 0; r < kTokens; ++r) {
          att.row(r) = (att.row(r).array() - att.row(r).maxCoeff()).exp();
          att.row(r) /= att.row(r).sum();
        }
        ctx.block(b * kTokens, h * dk, kTokens, dk) = att * V.block(b * kTokens, h * dk, kTokens, dk);
      }
    RowMatrixXf y = x + o[l].forward(ctx);
    // LayerNorm over each frame's whole (16,6) slab: view the frames as rows of 96.
    const RowMatrixXf slab = norm[l].forward(Eigen::Map<const RowMatrixXf>(y.data(), B, kTokens * kDim));
    x = Eigen::Map<const RowMatrixXf>(slab.data(), B * kTokens, kDim);
  }
  return Eigen::Map<const RowMatrixXf>(x.data(), B, kTokens * kDim);
}

RowMatrixXf leaky_relu(const RowMatrixXf& x) { return x.cwiseMax(0.2f * x); }

RowMatrixXf hcat(std::initializer_list<const RowMatrixXf*> parts) {
  Eigen::Index rows = (*parts.begin())->rows(), cols = 0;
  for (const RowMatrixXf* p : parts) cols += p->cols();
  RowMatrixXf y(rows, cols);
  Eigen::Index at = 0;
  for (const RowMatrixXf* p : parts) {
    y.middleCols(at, p->cols()) = *p;
    at += p->cols();
  }
  return y;
}

RowMatrixXf project_rot6d(const RowMatrixXf& x) {
  RowMatrixXf y(x.rows(), x.cols());
  for (Eigen::Index r = 0; r < x.rows(); ++r)
    for (Eigen::Index g = 0; g + 6 <= x.cols(); g += 6) {
      // F.normalize: x / max(|x|, 1e-12)
      const Eigen::Vector3f a1 = x.block<1, 3>(r, g).transpose(), a2 = x.block<1, 3>(r, g + 3).transpose();
      const Eigen::Vector3f b1 = a1 / std::max(a1.norm(), 1e-12f);
      const Eigen::Vector3f u = a2 - b1.dot(a2) * b1;
      const Eigen::Vector3f b2 = u / std::max(u.norm(), 1e-12f);
      y.block<1, 3>(r, g) = b1.transpose();
      y.block<1, 3>(r, g + 3) = b2.transpose();
    }
  return y;
}

}  // namespace imos::net
