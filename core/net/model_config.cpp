#include "net/model_config.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace imos::net {

ModelConfig ModelConfig::from_preset(const std::string& preset) {
  ModelConfig c;
  c.preset = preset;
  if (preset == "paper") return c;
  if (preset == "compact") {
    // Measured on 2 cores (docs/model.md): the reference 4096/1024/2048 arm blocks hold ~17 M
    // parameters that a few thousand training windows cannot use; 512/256/512 keep the shape.
    c.arm_cond = 128, c.arm_enc1 = 512, c.arm_enc2 = 256, c.arm_dec1 = 512;
    c.body_cond = 64, c.body_enc1 = 500, c.body_enc2 = 250, c.body_dec1 = 500;
    return c;
  }
  throw std::invalid_argument("unknown model preset '" + preset + "' (expected: compact, paper)");
}

#define IMOS_CONFIG_FIELDS(X)                                                                    \
  X(preset) X(text_dim) X(num_objects) X(hidden) X(arm_cond) X(arm_enc1) X(arm_enc2) X(arm_dec1) \
  X(arm_latent) X(body_cond) X(body_enc1) X(body_enc2) X(body_dec1) X(body_latent) X(att_layers)  \
  X(att_heads) X(att_dk) X(use_attention) X(onehot_intent) X(whole_body)

std::string ModelConfig::to_json() const {
  nlohmann::json j;
#define X(f) j[#f] = f;
  IMOS_CONFIG_FIELDS(X)
#undef X
  return j.dump();
}

ModelConfig ModelConfig::from_json(const std::string& s) {
  ModelConfig c;
  try {
    const nlohmann::json j = nlohmann::json::parse(s);
#define X(f) if (j.contains(#f)) j.at(#f).get_to(c.f);
    IMOS_CONFIG_FIELDS(X)
#undef X
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("model config: ") + e.what());
  }
  return c;
}

}  // namespace imos::net
