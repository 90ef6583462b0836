#include "model/cvae.h"

namespace imos::model {

namespace {
constexpr int64_t kBetas = 10;
torch::Tensor flat(const torch::Tensor& t) { return t.reshape({t.size(0), -1}); }
}  // namespace

ArmCvaeImpl::ArmCvaeImpl(const ModelConfig& c) : cfg(c) {
  const int64_t H = c.hidden, cin = kBetas + c.text_dim;
  cond_norm = register_module("cond_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({cin})));
  cond_rb = register_module("cond_rb", ResBlock(cin, c.arm_cond, H));
  const int64_t post_in = kArmDim + 3 + c.arm_cond;
  post_norm = register_module("post_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({post_in})));
  post_rb1 = register_module("post_rb1", ResBlock(post_in, c.arm_enc1, H));
  post_rb2 = register_module("post_rb2", ResBlock(post_in + c.arm_enc1, c.arm_enc2, H));
  post_mu = register_module("post_mu", torch::nn::Linear(c.arm_enc2, c.arm_latent));
  post_lv = register_module("post_lv", torch::nn::Linear(c.arm_enc2, c.arm_latent));
  const int64_t prior_in = kPast * (kArmDim + 3) + c.arm_cond;
  prior_norm = register_module("prior_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({prior_in})));
  prior_rb1 = register_module("prior_rb1", ResBlock(prior_in, c.arm_enc1, H));
  prior_rb2 = register_module("prior_rb2", ResBlock(prior_in + c.arm_enc1, c.arm_enc2, H));
  prior_mu = register_module("prior_mu", torch::nn::Linear(c.arm_enc2, c.arm_latent));
  prior_lv = register_module("prior_lv", torch::nn::Linear(c.arm_enc2, c.arm_latent));
  const int64_t dec_in = c.arm_cond + c.arm_latent + kPast * (kArmDim + 3);
  dec_norm = register_module("dec_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dec_in})));
  dec_rb1 = register_module("dec_rb1", ResBlock(dec_in, c.arm_dec1, H));
  dec_rb2 = register_module("dec_rb2", ResBlock(dec_in + c.arm_dec1, kArmDim, H, /*final_nl=*/false));
  init_weights(*this);
}

torch::Tensor ArmCvaeImpl::condition(const torch::Tensor& betas, const torch::Tensor& text) {
  return cond_rb->forward(cond_norm->forward(torch::cat({betas, text}, 1)));
}

Gaussian ArmCvaeImpl::posterior(const torch::Tensor& cond, const torch::Tensor& a_t, const torch::Tensor& o_t) {
  const torch::Tensor x0 = post_norm->forward(torch::cat({a_t, o_t, cond}, 1));
  const torch::Tensor x2 = post_rb2->forward(torch::cat({x0, post_rb1->forward(x0)}, 1));
  return {post_mu->forward(x2), post_lv->forward(x2)};
}

Gaussian ArmCvaeImpl::prior(const torch::Tensor& cond, const torch::Tensor& a_past, const torch::Tensor& o_past) {
  const torch::Tensor x0 = prior_norm->forward(torch::cat({flat(a_past), flat(o_past), cond}, 1));
  const torch::Tensor x2 = prior_rb2->forward(torch::cat({x0, prior_rb1->forward(x0)}, 1));
  return {prior_mu->forward(x2), prior_lv->forward(x2)};
}

torch::Tensor ArmCvaeImpl::decode(const torch::Tensor& cond, const torch::Tensor& z, const torch::Tensor& a_past,
                                  const torch::Tensor& o_past) {
  const torch::Tensor y0 = torch::cat({cond, z, flat(a_past), flat(o_past)}, 1);
  const torch::Tensor y2 = dec_rb1->forward(dec_norm->forward(y0));
  return dec_rb2->forward(torch::cat({y0, y2}, 1)) + a_past.select(1, kPast - 1);
}

BodyCvaeImpl::BodyCvaeImpl(const ModelConfig& c) : cfg(c) {
  const int64_t H = c.hidden, cin = kBetas + c.num_objects + c.text_dim;
  cond_norm = register_module("cond_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({cin})));
  cond_rb = register_module("cond_rb", ResBlock(cin, c.body_cond, H));
  if (c.use_attention)
    attention = register_module("attention", JointAttention(kBodyJoints, 6, c.att_layers, c.att_heads, c.att_dk));
  const int64_t xp = kPast * kBodyDim + kPast * kArmDim + (c.whole_body ? 0 : kArmDim) + kPast * kObjDim +
                     kPast * 3 + c.body_cond;
  enc_norm = register_module("enc_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({xp})));
  enc_rb1 = register_module("enc_rb1", ResBlock(xp, c.body_enc1, H));
  enc_rb2 = register_module("enc_rb2", ResBlock(xp + c.body_enc1, c.body_enc2, H));
  enc_mu = register_module("enc_mu", torch::nn::Linear(c.body_enc2, c.body_latent));
  enc_lv = register_module("enc_lv", torch::nn::Linear(c.body_enc2, c.body_latent));
  const int64_t dec_in = c.body_latent + xp;
  dec_norm = register_module("dec_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({dec_in})));
  dec_rb1 = register_module("dec_rb1", ResBlock(dec_in, c.body_dec1, H));
  dec_rb2 = register_module("dec_rb2", ResBlock(dec_in + c.body_dec1, output_dim(), H, /*final_nl=*/false));
  init_weights(*this);
}

torch::Tensor BodyCvaeImpl::condition(const torch::Tensor& betas, const torch::Tensor& obj_onehot,
                                      const torch::Tensor& text) {
  return cond_rb->forward(cond_norm->forward(torch::cat({betas, obj_onehot, text}, 1)));
}

torch::Tensor BodyCvaeImpl::features(const torch::Tensor& cond, const torch::Tensor& b_past, const torch::Tensor& a_past,
                                     const torch::Tensor& a_t, const torch::Tensor& o_past,
                                     const torch::Tensor& v_past) {
  const int64_t B = b_past.size(0);
  torch::Tensor body = b_past;
  if (attention) {
    // Shared weights over the 4 frames: fold them into the batch, tokens = 16 joints x 6D.
    body = attention->forward(b_past.reshape({B * kPast, kBodyJoints, 6})).reshape({B, kPast * kBodyDim});
  }
  std::vector<torch::Tensor> parts{flat(body), flat(a_past)};
  if (!cfg.whole_body) parts.push_back(a_t);
  parts.insert(parts.end(), {flat(o_past), flat(v_past * kVelocityScale), cond});
  return torch::cat(parts, 1);
}

Gaussian BodyCvaeImpl::encode(const torch::Tensor& xp) {
  const torch::Tensor x0 = enc_norm->forward(xp);
  const torch::Tensor x2 = enc_rb2->forward(torch::cat({x0, enc_rb1->forward(x0)}, 1));
  return {enc_mu->forward(x2), enc_lv->forward(x2)};
}

torch::Tensor BodyCvaeImpl::decode(const torch::Tensor& z, const torch::Tensor& xp) {
  const torch::Tensor y0 = torch::cat({z, xp}, 1);
  const torch::Tensor y2 = dec_rb1->forward(dec_norm->forward(y0));
  return dec_rb2->forward(torch::cat({y0, y2}, 1));
}

}  // namespace imos::model
