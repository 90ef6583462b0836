#include "net/network.h"

#include <stdexcept>

namespace imos::net {

namespace {

/// Columns [first, first + n) of each of the 4 frames of a (K, 4*stride) window, concatenated.
RowMatrixXf per_frame_columns(const RowMatrixXf& window, int stride, int first, int n) {
  RowMatrixXf y(window.rows(), kPast * n);
  for (int f = 0; f < kPast; ++f) y.middleCols(f * n, n) = window.middleCols(f * stride + first, n);
  return y;
}

RowMatrixXf last_frame(const RowMatrixXf& window, int stride) { return window.rightCols(stride); }

}  // namespace

RowMatrixXf Network::Gaussian::sample(const RowMatrixXf& x, const RowMatrixXf& eps) const {
  return mu.forward(x).array() + (0.5f * logvar.forward(x).array()).exp() * eps.array();
}

Network::Network(Checkpoint checkpoint)
    : checkpoint_(std::move(checkpoint)),
      cfg_(checkpoint_.config),
      intents_(checkpoint_.intents),
      objects_(checkpoint_.objects),
      intent_table_(checkpoint_.intent_embeddings) {
  const Checkpoint& c = checkpoint_;
  const int H = cfg_.hidden, text = cfg_.text_dim;
  if (!cfg_.whole_body) {
    const int cin = kNumBetas + text;
    arm_cond_norm_ = LayerNorm(c, "arm.cond_norm", {cin});
    arm_cond_rb_ = ResBlock(c, "arm.cond_rb", cin, cfg_.arm_cond, H);
    const int prior_in = kPast * (kArmDim + 3) + cfg_.arm_cond;
    arm_prior_norm_ = LayerNorm(c, "arm.prior_norm", {prior_in});
    arm_prior_rb1_ = ResBlock(c, "arm.prior_rb1", prior_in, cfg_.arm_enc1, H);
    arm_prior_rb2_ = ResBlock(c, "arm.prior_rb2", prior_in + cfg_.arm_enc1, cfg_.arm_enc2, H);
    arm_prior_ = {Linear(c, "arm.prior_mu", cfg_.arm_enc2, cfg_.arm_latent),
                  Linear(c, "arm.prior_lv", cfg_.arm_enc2, cfg_.arm_latent)};
    const int dec_in = cfg_.arm_cond + cfg_.arm_latent + kPast * (kArmDim + 3);
    arm_dec_norm_ = LayerNorm(c, "arm.dec_norm", {dec_in});
    arm_dec_rb1_ = ResBlock(c, "arm.dec_rb1", dec_in, cfg_.arm_dec1, H);
    arm_dec_rb2_ = ResBlock(c, "arm.dec_rb2", dec_in + cfg_.arm_dec1, kArmDim, H, /*final_nl=*/false);
  }
  const int cin = kNumBetas + cfg_.num_objects + text;
  body_cond_norm_ = LayerNorm(c, "body.cond_norm", {cin});
  body_cond_rb_ = ResBlock(c, "body.cond_rb", cin, cfg_.body_cond, H);
  if (cfg_.use_attention) attention_ = JointAttention(c, "body.attention", cfg_.att_layers, cfg_.att_heads, cfg_.att_dk);
  const int xp = kPast * kBodyDim + kPast * kArmDim + (cfg_.whole_body ? 0 : kArmDim) + kPast * kObjDim + kPast * 3 +
                 cfg_.body_cond;
  body_enc_norm_ = LayerNorm(c, "body.enc_norm", {xp});
  body_enc_rb1_ = ResBlock(c, "body.enc_rb1", xp, cfg_.body_enc1, H);
  body_enc_rb2_ = ResBlock(c, "body.enc_rb2", xp + cfg_.body_enc1, cfg_.body_enc2, H);
  body_enc_ = {Linear(c, "body.enc_mu", cfg_.body_enc2, cfg_.body_latent),
               Linear(c, "body.enc_lv", cfg_.body_enc2, cfg_.body_latent)};
  const int dec_in = cfg_.body_latent + xp;
  const int out = kBodyDim + 3 + (cfg_.whole_body ? kArmDim : 0);
  body_dec_norm_ = LayerNorm(c, "body.dec_norm", {dec_in});
  body_dec_rb1_ = ResBlock(c, "body.dec_rb1", dec_in, cfg_.body_dec1, H);
  body_dec_rb2_ = ResBlock(c, "body.dec_rb2", dec_in + cfg_.body_dec1, out, H, /*final_nl=*/false);
}

int Network::index_of_intent(const std::string& s) const {
  for (size_t i = 0; i < intents_.size(); ++i)
    if (intents_[i] == s) return static_cast<int>(i);
  return -1;
}

int Network::index_of_object(const std::string& s) const {
  for (size_t i = 0; i < objects_.size(); ++i)
    if (objects_[i] == s) return static_cast<int>(i);
  return -1;
}

Conditions Network::conditions(const RowMatrixXf& betas, const std::vector<int>& intent,
                               const std::vector<int>& object) const {
  const Eigen::Index K = betas.rows();
  if (betas.cols() != kNumBetas || static_cast<Eigen::Index>(intent.size()) != K ||
      static_cast<Eigen::Index>(object.size()) != K)
    throw std::invalid_argument("Network::conditions: expected betas (K,10) and K intent and object indices");
  RowMatrixXf text(K, cfg_.text_dim), onehot = RowMatrixXf::Zero(K, cfg_.num_objects);
  for (Eigen::Index k = 0; k < K; ++k) {
    if (intent[k] < 0 || intent[k] >= intent_table_.rows() || object[k] < 0 || object[k] >= cfg_.num_objects)
      throw std::invalid_argument("Network::conditions: intent or object index out of range");
    text.row(k) = intent_table_.row(intent[k]);
    onehot(k, object[k]) = 1.f;
  }
  Conditions c;
  if (!cfg_.whole_body) c.arm = arm_cond_rb_.forward(arm_cond_norm_.forward(hcat({&betas, &text})));
  c.body = body_cond_rb_.forward(body_cond_norm_.forward(hcat({&betas, &onehot, &text})));
  return c;
}

StepResult Network::step(const Conditions& cond, const PastWindow& past, const RowMatrixXf& eps_arm,
                         const RowMatrixXf& eps_body) const {
  StepResult r;
  RowMatrixXf arms_t;  // the arm decoder's output, as the body module sees it (before projection)
  if (!cfg_.whole_body) {
    const RowMatrixXf o_tr = per_frame_columns(past.object, kObjDim, 0, 3);  // the arm module sees translation only
    const RowMatrixXf x0 = arm_prior_norm_.forward(hcat({&past.arms, &o_tr, &cond.arm}));
    const RowMatrixXf x1 = arm_prior_rb1_.forward(x0);
    const RowMatrixXf x2 = arm_prior_rb2_.forward(hcat({&x0, &x1}));
    const RowMatrixXf z = arm_prior_.sample(x2, eps_arm);
    const RowMatrixXf y0 = hcat({&cond.arm, &z, &past.arms, &o_tr});
    const RowMatrixXf y2 = arm_dec_rb1_.forward(arm_dec_norm_.forward(y0));
    arms_t = arm_dec_rb2_.forward(hcat({&y0, &y2})) + last_frame(past.arms, kArmDim);
  }
  const Eigen::Index K = past.body.rows();
  // The past body through the joint attention, frame by frame (shared weights).
  RowMatrixXf body = past.body;
  if (cfg_.use_attention) {
    const RowMatrixXf frames = attention_.forward(Eigen::Map<const RowMatrixXf>(past.body.data(), K * kPast, kBodyDim));
    body = Eigen::Map<const RowMatrixXf>(frames.data(), K, kPast * kBodyDim);
  }
  const RowMatrixXf v_cm = past.root_velocity * kVelocityScale;
  const RowMatrixXf xp = cfg_.whole_body ? hcat({&body, &past.arms, &past.object, &v_cm, &cond.body})
                                         : hcat({&body, &past.arms, &arms_t, &past.object, &v_cm, &cond.body});
  const RowMatrixXf x0 = body_enc_norm_.forward(xp);
  const RowMatrixXf x1 = body_enc_rb1_.forward(x0);
  const RowMatrixXf x2 = body_enc_rb2_.forward(hcat({&x0, &x1}));
  const RowMatrixXf z = body_enc_.sample(x2, eps_body);
  const RowMatrixXf y0 = hcat({&z, &xp});
  const RowMatrixXf y2 = body_dec_rb1_.forward(body_dec_norm_.forward(y0));
  const RowMatrixXf y = body_dec_rb2_.forward(hcat({&y0, &y2}));
  // Residual on the last past frame, the velocity bounded (model/imos_model.cpp).
  r.body = project_rot6d(y.leftCols(kBodyDim) + last_frame(past.body, kBodyDim));
  r.root_velocity = kMaxRootVelocity * (y.middleCols(kBodyDim, 3) / (kVelocityScale * kMaxRootVelocity)).array().tanh();
  if (cfg_.whole_body) arms_t = y.middleCols(kBodyDim + 3, kArmDim) + last_frame(past.arms, kArmDim);
  r.arms = project_rot6d(arms_t);
  return r;
}

}  // namespace imos::net
