// The two decoupled CVAEs of IMoS (imos-method.md §1.6-1.9), without the reference's defects:
// one joint order (SMPL-X 16..21) everywhere, log-variance heads (not a raw sigma), linear
// output layers, and a root-velocity output so that the body moves (the reference copies the
// ground-truth translation, which a user does not have).
#ifndef IMOS_MODEL_CVAE_H_
#define IMOS_MODEL_CVAE_H_

#include <torch/torch.h>

#include "model/layers.h"
#include "net/model_config.h"

namespace imos::model {

// The sizes and constants are shared with the torch-free forward pass (net/network.h).
using net::kArmDim;
using net::kBodyDim;
using net::kBodyJoints;
using net::kMaxRootVelocity;
using net::kObjDim;
using net::kPast;
using net::kVelocityScale;
using net::kWindow;
using net::ModelConfig;

/// Gaussian head: mu and log-variance.
struct Gaussian {
  torch::Tensor mu, logvar;
  /// z = mu + exp(logvar/2) * eps
  torch::Tensor sample(const torch::Tensor& eps) const { return mu + torch::exp(0.5 * logvar) * eps; }
  /// KL(q || N(0,I)) = -0.5 mean(1 + logvar - mu^2 - exp(logvar))
  torch::Tensor kl() const { return -0.5 * torch::mean(1 + logvar - mu * mu - torch::exp(logvar)); }
};

/// Arm module. Inputs per step (B = batch):
///   cond (B, arm_cond): condition features of betas and intent (condition())
///   a_past (B, 4, 36): 6D of joints 16..21 at t-4..t-1;  o_past (B, 4, 3): object translation
///   a_t (B, 36), o_t (B, 3): the present, only for the posterior (training)
/// Output a_t = decoder(cond, z, a_past, o_past) + a_{t-1} (residual on the last past frame).
struct ArmCvaeImpl : torch::nn::Module {
  explicit ArmCvaeImpl(const ModelConfig& c);
  /// betas (B,10), text (B,text_dim) -> (B, arm_cond)
  torch::Tensor condition(const torch::Tensor& betas, const torch::Tensor& text);
  Gaussian posterior(const torch::Tensor& cond, const torch::Tensor& a_t, const torch::Tensor& o_t);
  Gaussian prior(const torch::Tensor& cond, const torch::Tensor& a_past, const torch::Tensor& o_past);
  torch::Tensor decode(const torch::Tensor& cond, const torch::Tensor& z, const torch::Tensor& a_past,
                       const torch::Tensor& o_past);

  ModelConfig cfg;
  torch::nn::LayerNorm cond_norm{nullptr}, post_norm{nullptr}, prior_norm{nullptr}, dec_norm{nullptr};
  ResBlock cond_rb{nullptr}, post_rb1{nullptr}, post_rb2{nullptr}, prior_rb1{nullptr}, prior_rb2{nullptr},
      dec_rb1{nullptr}, dec_rb2{nullptr};
  torch::nn::Linear post_mu{nullptr}, post_lv{nullptr}, prior_mu{nullptr}, prior_lv{nullptr};
};
TORCH_MODULE(ArmCvae);

/// Body module (joints 0..15 and the root velocity; with `whole_body` also the arms).
/// Inputs per step:
///   cond (B, body_cond): betas, object one-hot and intent (condition())
///   b_past (B, 4, 96): 6D of joints 0..15 at t-4..t-1, through the joint self-attention
///   a_past (B, 4, 36), a_t (B, 36): arms (a_t omitted when whole_body)
///   o_past (B, 4, 9): object translation + 6D at t-4..t-1 (the last one is also the "current"
///     object: imos feeds the same thing in training and synthesis, unlike the reference)
///   v_past (B, 4, 3): root velocity (metres per key frame) at t-4..t-1
/// A single encoder that never sees the body at t (a learned conditional prior, as the code).
/// Output: body 6D (B,96) = decoder + b_{t-1}; root velocity (B,3); arms (B,36) when whole_body.
struct BodyCvaeImpl : torch::nn::Module {
  explicit BodyCvaeImpl(const ModelConfig& c);
  torch::Tensor condition(const torch::Tensor& betas, const torch::Tensor& obj_onehot, const torch::Tensor& text);
  /// The encoder input Xp (B, n) built from the past window and the present arms.
  torch::Tensor features(const torch::Tensor& cond, const torch::Tensor& b_past, const torch::Tensor& a_past,
                         const torch::Tensor& a_t, const torch::Tensor& o_past, const torch::Tensor& v_past);
  Gaussian encode(const torch::Tensor& xp);
  /// -> (B, 96 + 3 [+ 36]) raw decoder output (before the residual)
  torch::Tensor decode(const torch::Tensor& z, const torch::Tensor& xp);
  int64_t output_dim() const { return kBodyDim + 3 + (cfg.whole_body ? kArmDim : 0); }

  ModelConfig cfg;
  JointAttention attention{nullptr};
  torch::nn::LayerNorm cond_norm{nullptr}, enc_norm{nullptr}, dec_norm{nullptr};
  ResBlock cond_rb{nullptr}, enc_rb1{nullptr}, enc_rb2{nullptr}, dec_rb1{nullptr}, dec_rb2{nullptr};
  torch::nn::Linear enc_mu{nullptr}, enc_lv{nullptr};
};
TORCH_MODULE(BodyCvae);

}  // namespace imos::model

#endif  // IMOS_MODEL_CVAE_H_
