// The IMoS generator: condition encoders, the arm and body CVAEs, the differentiable body
// (joint loss), and the vocabulary it was trained on (intent names and their embeddings,
// object names), with checkpoint I/O. One autoregressive step is `step()`, shared by training
// and synthesis so that both feed the networks the same things.
#ifndef IMOS_MODEL_IMOS_MODEL_H_
#define IMOS_MODEL_IMOS_MODEL_H_

#include <torch/torch.h>

#include <optional>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "model/body_fk.h"
#include "model/cvae.h"

namespace imos::model {

/// The past window and labels of one step, batched (B).
struct StepInput {
  torch::Tensor arm_cond, body_cond;  ///< from conditions()
  torch::Tensor a_past;  ///< (B,4,36) arms 6D, t-4..t-1
  torch::Tensor b_past;  ///< (B,4,96) body 6D
  torch::Tensor o_past;  ///< (B,4,9) object translation + 6D
  torch::Tensor v_past;  ///< (B,4,3) root velocity, metres per key frame
  // Training only: the present, for the arm posterior (and teacher-forced arms for the body).
  torch::Tensor a_t;     ///< (B,36) or undefined
  torch::Tensor o_t;     ///< (B,3) object translation at t, or undefined
};

struct StepOutput {
  torch::Tensor a_t, b_t, v_t;   ///< (B,36), (B,96), (B,3)
  torch::Tensor kl_arm, kl_arm_prior, kl_body;  ///< scalars (undefined when not computed)
};

struct ImosModelImpl : torch::nn::Module {
  ImosModelImpl(const ModelConfig& cfg, const body::BodyModel& body, std::vector<std::string> intents,
                torch::Tensor intent_embeddings, std::vector<std::string> objects);

  /// Condition features for betas (B,10), intent indices (B,) and object indices (B,).
  void conditions(const torch::Tensor& betas, const torch::Tensor& intent, const torch::Tensor& object,
                  StepInput& in);
  /// One step. `posterior`: draw the arm latent from the posterior (needs in.a_t, in.o_t)
  /// instead of the prior. `teacher_arms`: the body sees in.a_t instead of the predicted arms.
  /// `eps_arm` (B,arm_latent), `eps_body` (B,body_latent): the noise (zeros: the mean).
  StepOutput step(const StepInput& in, bool posterior, bool teacher_arms, const torch::Tensor& eps_arm,
                  const torch::Tensor& eps_body);

  ModelConfig cfg;
  ArmCvae arm{nullptr};
  BodyCvae body{nullptr};
  BodyFk fk{nullptr};
  torch::Tensor intent_table;  ///< (num_intents, text_dim) buffer: embeddings of the trained intents
  std::vector<std::string> intents, objects;
};
TORCH_MODULE(ImosModel);

/// Writes parameters, buffers, config and vocabulary to `path` atomically.
void save_model(ImosModel& m, const std::string& path);
/// Reads a checkpoint written by save_model; the body model provides the FK rest joints.
/// Throws IoError naming the file for a missing, corrupt or incompatible checkpoint.
ImosModel load_model(const std::string& path, const body::BodyModel& body);

}  // namespace imos::model

#endif  // IMOS_MODEL_IMOS_MODEL_H_
