// Sizes and switches of the IMoS networks. Two presets: `paper` (the reference widths,
// imos-method.md §1.6-1.8) and `compact` (sized for a 2-core CPU; docs/model.md says why).
// Torch-free: the CLI, the bindings and the torch-free forward pass (net/network.h) read it.
#ifndef IMOS_NET_MODEL_CONFIG_H_
#define IMOS_NET_MODEL_CONFIG_H_

#include <string>

namespace imos::net {

constexpr int kWindow = 15;     ///< T: key frames per training window
constexpr int kPast = 4;        ///< k: past frames the CVAEs see
constexpr int kArmJoints = 6;   ///< joints 16..21 (shoulders, elbows, wrists), SMPL-X order
constexpr int kBodyJoints = 16; ///< joints 0..15
constexpr int kArmDim = kArmJoints * 6;    ///< 36
constexpr int kBodyDim = kBodyJoints * 6;  ///< 96
constexpr int kObjDim = 9;      ///< object translation (3) + 6D orientation (6)
/// The root velocity enters and leaves the body module in centimetres per key frame: in metres
/// (~0.002) the network needs large weights to use it, and fed back over 11 steps such a gain
/// makes the root run away.
constexpr float kVelocityScale = 100.f;
/// Bound of the root velocity output, metres per key frame (soft: v = b tanh(y / b)). The data's
/// fastest root moves 0.034 m per key frame; without a bound, a rollout that leaves the data
/// can feed a growing velocity back until it overflows.
constexpr float kMaxRootVelocity = 0.1f;

struct ModelConfig {
  std::string preset = "compact";
  int text_dim = 100;        ///< intent embedding size (GloVe 100, one-hot 29)
  int num_objects = 51;      ///< object one-hot size (the catalog at training time)
  int hidden = 256;          ///< ResBlock hidden width (256 in every reference block)
  // Arm module (latent 32).
  int arm_cond = 400, arm_enc1 = 4096, arm_enc2 = 1024, arm_dec1 = 2048, arm_latent = 32;
  // Body module (latent 100).
  int body_cond = 70, body_enc1 = 500, body_enc2 = 250, body_dec1 = 500, body_latent = 100;
  int att_layers = 4, att_heads = 4, att_dk = 16;
  // Ablations.
  bool use_attention = true;  ///< false: past body frames enter the body module flattened
  bool onehot_intent = false; ///< the intent embedding is a 29-D one-hot (paper ablation 1)
  bool whole_body = false;    ///< one CVAE for arms and body instead of two

  /// "paper" or "compact"; throws std::invalid_argument otherwise.
  static ModelConfig from_preset(const std::string& preset);
  std::string to_json() const;
  static ModelConfig from_json(const std::string& json);  ///< throws std::invalid_argument
};

}  // namespace imos::net

#endif  // IMOS_NET_MODEL_CONFIG_H_
