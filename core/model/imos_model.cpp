#include "model/imos_model.h"

#include "io/io_error.h"
#include "model/tensor_convert.h"
#include "net/checkpoint.h"

namespace imos::model {

ImosModelImpl::ImosModelImpl(const ModelConfig& c, const body::BodyModel& bm, std::vector<std::string> intents_,
                             torch::Tensor embeddings, std::vector<std::string> objects_)
    : cfg(c), intents(std::move(intents_)), objects(std::move(objects_)) {
  cfg.text_dim = static_cast<int>(embeddings.size(1));
  cfg.num_objects = static_cast<int>(objects.size());
  if (!cfg.whole_body) arm = register_module("arm", ArmCvae(cfg));
  body = register_module("body", BodyCvae(cfg));
  fk = register_module("fk", BodyFk(bm));
  intent_table = register_buffer("intent_table", embeddings.to(torch::kFloat32).contiguous());
}

void ImosModelImpl::conditions(const torch::Tensor& betas, const torch::Tensor& intent, const torch::Tensor& object,
                               StepInput& in) {
  const torch::Tensor text = intent_table.index_select(0, intent);
  const torch::Tensor onehot = torch::one_hot(object, cfg.num_objects).to(torch::kFloat32);
  if (arm) in.arm_cond = arm->condition(betas, text);
  in.body_cond = body->condition(betas, onehot, text);
}

namespace {
// (B, 6n) -> the nearest valid 6D rotations (Gram-Schmidt). Fed back over 11 autoregressive
// steps, unprojected residual outputs drift off the rotation manifold and grow without bound.
torch::Tensor project_rot6d(const torch::Tensor& x) {
  const int64_t B = x.size(0);
  return rot6d_from_matrix(matrix_from_rot6d(x.reshape({B, -1, 6}))).reshape({B, -1});
}
}  // namespace

StepOutput ImosModelImpl::step(const StepInput& in, bool posterior, bool teacher_arms, const torch::Tensor& eps_arm,
                               const torch::Tensor& eps_body) {
  StepOutput out;
  torch::Tensor arms_for_body;
  if (arm) {
    const torch::Tensor o_tr = in.o_past.narrow(2, 0, 3);  // the arm module sees translation only
    const Gaussian prior = arm->prior(in.arm_cond, in.a_past, o_tr);
    Gaussian q = prior;
    if (in.a_t.defined() && in.o_t.defined()) {
      const Gaussian post = arm->posterior(in.arm_cond, in.a_t, in.o_t);
      out.kl_arm = post.kl();
      if (posterior) q = post;
    }
    out.kl_arm_prior = prior.kl();
    out.a_t = arm->decode(in.arm_cond, q.sample(eps_arm), in.a_past, o_tr);
    arms_for_body = teacher_arms && in.a_t.defined() ? in.a_t : out.a_t;
  }
  const torch::Tensor xp = body->features(in.body_cond, in.b_past, in.a_past, arms_for_body, in.o_past, in.v_past);
  const Gaussian g = body->encode(xp);
  out.kl_body = g.kl();
  const torch::Tensor y = body->decode(g.sample(eps_body), xp);
  // Residual on the last past frame, as the arm module (the reference's body decoder outputs
  // absolute 6D; the residual trains much faster on a CPU budget: docs/model.md).
  out.b_t = project_rot6d(y.narrow(1, 0, kBodyDim) + in.b_past.select(1, kPast - 1));
  out.v_t = kMaxRootVelocity * torch::tanh(y.narrow(1, kBodyDim, 3) / (kVelocityScale * kMaxRootVelocity));
  if (cfg.whole_body) out.a_t = y.narrow(1, kBodyDim + 3, kArmDim) + in.a_past.select(1, kPast - 1);
  if (out.a_t.defined()) out.a_t = project_rot6d(out.a_t);
  return out;
}

namespace {
// Stored in the checkpoint: every parameter and buffer but the FK's, which come from the body
// file, and the intent table, which is the checkpoint's intent_embeddings.
bool stored(const std::string& name) { return name.rfind("fk.", 0) != 0 && name != "intent_table"; }

net::WeightArray weight_array(const torch::Tensor& t) {
  const torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
  return net::WeightArray::from_floats({c.sizes().begin(), c.sizes().end()}, c.data_ptr<float>(), c.numel());
}
}  // namespace

void save_model(ImosModel& m, const std::string& path) {
  net::Checkpoint c;
  c.config = m->cfg;
  c.intents = m->intents;
  c.objects = m->objects;
  c.intent_embeddings = to_matrix(m->intent_table, m->intent_table.size(0));
  for (const auto& kv : m->named_parameters()) c.weights.emplace(kv.key(), weight_array(kv.value()));
  for (const auto& kv : m->named_buffers())
    if (stored(kv.key())) c.weights.emplace(kv.key(), weight_array(kv.value()));
  net::write_checkpoint(c, path);
}

ImosModel load_model(const std::string& path, const body::BodyModel& bm) {
  const net::Checkpoint c = net::read_checkpoint(path);
  ImosModel m(c.config, bm, c.intents, to_tensor(c.intent_embeddings), c.objects);
  torch::NoGradGuard no_grad;
  size_t used = 0;
  auto fill = [&](const std::string& name, torch::Tensor& t) {
    const std::vector<int64_t> shape(t.sizes().begin(), t.sizes().end());
    const net::WeightArray& w = c.weight(name, shape);
    t.copy_(torch::from_blob(const_cast<float*>(w.data()), shape, torch::kFloat32));
    ++used;
  };
  for (auto& kv : m->named_parameters()) fill(kv.key(), kv.value());
  for (auto& kv : m->named_buffers())
    if (stored(kv.key())) fill(kv.key(), kv.value());
  if (used != c.weights.size())
    throw IoError(path + ": holds " + std::to_string(c.weights.size()) + " weights, the network its config describes has " +
                  std::to_string(used));
  m->eval();
  return m;
}

}  // namespace imos::model
