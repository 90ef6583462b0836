#include "model/imos_model.h"

#include <cstdio>
#include <filesystem>

#include "io/io_error.h"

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

int ImosModelImpl::index_of_intent(const std::string& s) const {
  for (size_t i = 0; i < intents.size(); ++i)
    if (intents[i] == s) return static_cast<int>(i);
  return -1;
}

int ImosModelImpl::index_of_object(const std::string& s) const {
  for (size_t i = 0; i < objects.size(); ++i)
    if (objects[i] == s) return static_cast<int>(i);
  return -1;
}

namespace {
constexpr const char* kFormat = "imos-model-1";

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : "\n") + x;
  return s;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t b = 0;
  while (b <= s.size()) {
    const size_t e = s.find('\n', b);
    out.push_back(s.substr(b, e == std::string::npos ? std::string::npos : e - b));
    if (e == std::string::npos) break;
    b = e + 1;
  }
  return out;
}
}  // namespace

void save_model(ImosModel& m, const std::string& path) {
  torch::serialize::OutputArchive ar;
  ar.write("format", c10::IValue(std::string(kFormat)));
  ar.write("config", c10::IValue(m->cfg.to_json()));
  ar.write("intents", c10::IValue(join(m->intents)));
  ar.write("objects", c10::IValue(join(m->objects)));
  ar.write("intent_embeddings", m->intent_table);
  torch::serialize::OutputArchive weights;
  m->save(weights);
  ar.write("weights", weights);
  const std::string tmp = path + ".tmp";
  try {
    ar.save_to(tmp);
  } catch (const c10::Error& e) {
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot write checkpoint (" + e.what_without_backtrace() + ")");
  }
  std::filesystem::rename(tmp, path);
}

ImosModel load_model(const std::string& path, const body::BodyModel& bm) {
  if (!std::filesystem::exists(path)) throw IoError(path + ": no such model file");
  torch::serialize::InputArchive ar;
  c10::IValue format, config, intents, objects;
  torch::Tensor embeddings;
  try {
    ar.load_from(path);
    if (!ar.try_read("format", format) || !format.isString() || format.toStringRef() != kFormat)
      throw IoError(path + ": not an imos checkpoint (missing or unknown 'format', expected " + kFormat + ")");
    ar.read("config", config);
    ar.read("intents", intents);
    ar.read("objects", objects);
    ar.read("intent_embeddings", embeddings);
  } catch (const c10::Error& e) {
    throw IoError(path + ": corrupt or not an imos checkpoint (" + e.what_without_backtrace() + ")");
  }
  ModelConfig cfg;
  try {
    cfg = ModelConfig::from_json(config.toStringRef());
  } catch (const std::exception& e) {
    throw IoError(path + ": key 'config': " + e.what());
  }
  ImosModel m(cfg, bm, split(intents.toStringRef()), embeddings, split(objects.toStringRef()));
  try {
    torch::serialize::InputArchive weights;
    ar.read("weights", weights);
    m->load(weights);
  } catch (const c10::Error& e) {
    throw IoError(path + ": key 'weights': does not match the network described by its config (" +
                  std::string(e.what_without_backtrace()).substr(0, 200) + ")");
  }
  for (const auto& p : m->parameters())
    if (!torch::isfinite(p).all().item<bool>()) throw IoError(path + ": key 'weights': contains NaN or inf");
  m->eval();
  return m;
}

}  // namespace imos::model
