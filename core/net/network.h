// The trained IMoS networks without libtorch: the condition encoders and one autoregressive
// step of the arm and body CVAEs at synthesis time (latents from the learned priors), in
// Eigen. The same computation as model::ImosModelImpl::conditions() and step() with
// posterior = teacher_arms = false, on the weights of a checkpoint (net/checkpoint.h);
// tests/cpp/model/network_equivalence_test.cpp holds the two to 1e-5.
//
// Synthesis runs this path, so that `imos synthesize`, the Python module and the Blender add-on
// neither link nor start libtorch (its start-up alone costs ~0.65 s on Debian).
#ifndef IMOS_NET_NETWORK_H_
#define IMOS_NET_NETWORK_H_

#include <string>
#include <vector>

#include "math/types.h"
#include "net/checkpoint.h"
#include "net/layers.h"
#include "net/model_config.h"

namespace imos::net {

/// Condition features of K samples (computed once per motion).
struct Conditions {
  RowMatrixXf arm;   ///< (K, arm_cond); empty for the whole-body ablation
  RowMatrixXf body;  ///< (K, body_cond)
};

/// The past key frames t-4..t-1 of K samples, one row per sample, frames concatenated.
struct PastWindow {
  RowMatrixXf arms;           ///< (K, 4*36) 6D of joints 16..21
  RowMatrixXf body;           ///< (K, 4*96) 6D of joints 0..15
  RowMatrixXf object;         ///< (K, 4*9) object translation + 6D, in the window's frame
  RowMatrixXf root_velocity;  ///< (K, 4*3) metres per key frame
};

/// Key frame t of K samples.
struct StepResult {
  RowMatrixXf arms;           ///< (K, 36) valid 6D rotations
  RowMatrixXf body;           ///< (K, 96) valid 6D rotations
  RowMatrixXf root_velocity;  ///< (K, 3) metres per key frame
};

class Network {
 public:
  /// Builds the networks the checkpoint's config describes on its weights (kept, not copied).
  /// Throws IoError naming the file and key for a missing or misshaped weight.
  explicit Network(Checkpoint checkpoint);
  Network(const Network&) = delete;  // the layers point into checkpoint_
  Network& operator=(const Network&) = delete;

  const ModelConfig& config() const { return cfg_; }
  const std::vector<std::string>& intents() const { return intents_; }
  const std::vector<std::string>& objects() const { return objects_; }
  int index_of_intent(const std::string& intent) const;  ///< -1 when not trained on it
  int index_of_object(const std::string& object) const;  ///< -1 when not trained on it

  /// betas (K,10); intent and object: indices into intents() and objects(), one per sample.
  Conditions conditions(const RowMatrixXf& betas, const std::vector<int>& intent, const std::vector<int>& object) const;
  /// One step. eps_arm (K, arm_latent) and eps_body (K, body_latent): the latent noise (zeros:
  /// the prior means).
  StepResult step(const Conditions& cond, const PastWindow& past, const RowMatrixXf& eps_arm,
                  const RowMatrixXf& eps_body) const;

 private:
  struct Gaussian {
    Linear mu, logvar;
    /// z = mu + exp(logvar / 2) * eps
    RowMatrixXf sample(const RowMatrixXf& x, const RowMatrixXf& eps) const;
  };

  Checkpoint checkpoint_;  // the weights every layer below points into
  const ModelConfig& cfg_;
  const std::vector<std::string>& intents_;
  const std::vector<std::string>& objects_;
  const RowMatrixXf& intent_table_;  // (intents, text_dim)
  // Arm module (absent for the whole-body ablation): condition, prior, decoder.
  LayerNorm arm_cond_norm_, arm_prior_norm_, arm_dec_norm_;
  ResBlock arm_cond_rb_, arm_prior_rb1_, arm_prior_rb2_, arm_dec_rb1_, arm_dec_rb2_;
  Gaussian arm_prior_;
  // Body module: condition, joint attention, encoder (its conditional prior), decoder.
  LayerNorm body_cond_norm_, body_enc_norm_, body_dec_norm_;
  ResBlock body_cond_rb_, body_enc_rb1_, body_enc_rb2_, body_dec_rb1_, body_dec_rb2_;
  JointAttention attention_;
  Gaussian body_enc_;
};

}  // namespace imos::net

#endif  // IMOS_NET_NETWORK_H_
