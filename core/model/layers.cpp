#include "model/layers.h"

#include <cmath>

namespace imos::model {

ResBlockImpl::ResBlockImpl(int64_t fin, int64_t fout, int64_t hidden, bool final_nl_) : final_nl(final_nl_) {
  fc1 = register_module("fc1", torch::nn::Linear(fin, hidden));
  norm1 = register_module("norm1", torch::nn::LayerNorm(torch::nn::LayerNormOptions({hidden})));
  fc2 = register_module("fc2", torch::nn::Linear(hidden, fout));
  norm2 = register_module("norm2", torch::nn::LayerNorm(torch::nn::LayerNormOptions({fout})));
  drop = register_module("drop", torch::nn::Dropout(0.1));
  if (fin != fout) skip = register_module("skip", torch::nn::Linear(fin, fout));
}

torch::Tensor ResBlockImpl::forward(const torch::Tensor& x) {
  const torch::Tensor s = skip ? torch::leaky_relu(skip->forward(x), 0.2) : x;
  torch::Tensor h = drop->forward(torch::leaky_relu(norm1->forward(fc1->forward(x)), 0.2));
  h = norm2->forward(fc2->forward(h));
  torch::Tensor out = s + h;
  return final_nl ? torch::leaky_relu(out, 0.2) : out;
}

JointAttentionImpl::JointAttentionImpl(int64_t tokens_, int64_t dim_, int64_t layers, int64_t heads_, int64_t dk_)
    : tokens(tokens_), dim(dim_), heads(heads_), dk(dk_) {
  // PE[p, i] = sin(p / 10000^(2i/d)), PE[p, i+1] = cos(p / 10000^(2(i+1)/d)) for even i: the
  // reference's non-standard exponent (defect 17), kept because it is what the paper trained.
  pe = torch::zeros({tokens, dim});
  for (int64_t p = 0; p < tokens; ++p)
    for (int64_t i = 0; i + 1 < dim; i += 2) {
      pe[p][i] = std::sin(p / std::pow(10000.0, 2.0 * i / dim));
      pe[p][i + 1] = std::cos(p / std::pow(10000.0, 2.0 * (i + 1) / dim));
    }
  pe = register_buffer("pe", pe);
  for (int64_t l = 0; l < layers; ++l) {
    const std::string n = std::to_string(l);
    q.push_back(register_module("q" + n, torch::nn::Linear(torch::nn::LinearOptions(dim, heads * dk).bias(false))));
    k.push_back(register_module("k" + n, torch::nn::Linear(torch::nn::LinearOptions(dim, heads * dk).bias(false))));
    v.push_back(register_module("v" + n, torch::nn::Linear(torch::nn::LinearOptions(dim, heads * dk).bias(false))));
    o.push_back(register_module("o" + n, torch::nn::Linear(torch::nn::LinearOptions(heads * dk, dim).bias(false))));
    norm.push_back(register_module("norm" + n, torch::nn::LayerNorm(torch::nn::LayerNormOptions({tokens, dim}).eps(1e-6))));
  }
  drop = register_module("drop", torch::nn::Dropout(0.1));
}

torch::Tensor JointAttentionImpl::forward(const torch::Tensor& x_in) {
  torch::Tensor x = x_in + 1e-3 * pe;
  const int64_t B = x.size(0);
  for (size_t l = 0; l < q.size(); ++l) {
    // (B,16,6) -> (B,heads,16,dk)
    auto split = [&](const torch::Tensor& t) { return t.view({B, tokens, heads, dk}).transpose(1, 2); };
    const torch::Tensor qh = split(q[l]->forward(x)), kh = split(k[l]->forward(x)), vh = split(v[l]->forward(x));
    torch::Tensor att = torch::softmax(torch::matmul(qh / std::sqrt(double(dk)), kh.transpose(-2, -1)), -1);
    att = drop->forward(att);
    const torch::Tensor ctx = torch::matmul(att, vh).transpose(1, 2).reshape({B, tokens, heads * dk});
    x = norm[l]->forward(x + drop->forward(o[l]->forward(ctx)));
  }
  return x;
}

void init_weights(torch::nn::Module& m) {
  torch::NoGradGuard g;
  for (auto& sub : m.modules(/*include_self=*/false)) {
    if (auto* lin = sub->as<torch::nn::Linear>()) {
      lin->weight.normal_(0.0, 0.02);
      if (lin->bias.defined()) lin->bias.normal_(0.0, 0.02);
    }
  }
}

torch::Tensor matrix_from_rot6d(const torch::Tensor& d6) {
  const torch::Tensor a1 = d6.narrow(-1, 0, 3), a2 = d6.narrow(-1, 3, 3);
  const torch::Tensor b1 = torch::nn::functional::normalize(a1, torch::nn::functional::NormalizeFuncOptions().dim(-1));
  const torch::Tensor b2 = torch::nn::functional::normalize(a2 - (b1 * a2).sum(-1, true) * b1,
                                                            torch::nn::functional::NormalizeFuncOptions().dim(-1));
  const torch::Tensor b3 = torch::cross(b1, b2, -1);
  return torch::stack({b1, b2, b3}, -2);  // rows
}

torch::Tensor rot6d_from_matrix(const torch::Tensor& R) {
  auto sizes = R.sizes().vec();
  sizes.pop_back();
  sizes.back() = 6;
  return R.narrow(-2, 0, 2).reshape(sizes);
}

torch::Tensor matrix_from_axis_angle(const torch::Tensor& r) {
  const torch::Tensor theta2 = (r * r).sum(-1, true).unsqueeze(-1);          // (...,1,1)
  const torch::Tensor theta = torch::sqrt(theta2 + 1e-12);
  // sin(t)/t and (1-cos t)/t^2 with their series where t is tiny.
  const torch::Tensor small = theta2 < 1e-6;
  const torch::Tensor a = torch::where(small, 1 - theta2 / 6, torch::sin(theta) / theta);
  const torch::Tensor b = torch::where(small, 0.5 - theta2 / 24, (1 - torch::cos(theta)) / (theta2 + 1e-12));
  const torch::Tensor x = r.select(-1, 0), y = r.select(-1, 1), z = r.select(-1, 2), zero = torch::zeros_like(x);
  const torch::Tensor K = torch::stack({zero, -z, y, z, zero, -x, -y, x, zero}, -1).view(
      [&] { auto s = r.sizes().vec(); s.back() = 3; s.push_back(3); return s; }());
  const torch::Tensor I = torch::eye(3, r.options()).expand_as(K);
  return I + a * K + b * torch::matmul(K, K);
}

}  // namespace imos::model
