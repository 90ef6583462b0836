// Synthesis (`imos synthesize`, `imos.synthesize`): a trained IMoS model generates a motion for
// an intent and an object, autoregressively, from k = 4 seed frames.
//
// 1. The initial state: the choreographer performs a take of (intent, object) with the
//    requested betas (a training subject's style, picked by the seed) and the window of that
//    take (data/windows.h: 15 key frames over the contact interval) gives the first 4 key
//    frames: a subject standing at the table, the object just grasped by the procedural grasp.
// 2. Key frames t = 4..14: one network step each (net/network.h, the torch-free forward pass
//    of model/imos_model.h), latent noise drawn from the sample's seed, the root advanced by
//    the predicted velocity; the object keeps the pose it had relative to the holding wrist at
//    the last seed frame (the object/finger optimizer of the fitting stage replaces this rule
//    once it exists), fingers, jaw and eyes keep the seed's grasp.
// 3. The 15 key frames (at the window's key-frame rate, or retimed to `seconds`) are resampled
//    to `fps` with slerp (io/motion_resample.h), the object re-attached to the resampled wrist.
// Sample k of a request with seed s is the motion of seed s + k: `--samples K` gives K motions,
// each reproducible on its own.
//
// Torch-free: the CLI, the Python module and the Blender add-on synthesize without libtorch.
#ifndef IMOS_SYNTH_SYNTHESIZE_H_
#define IMOS_SYNTH_SYNTHESIZE_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "io/motion.h"

namespace imos::synth {

struct SynthRequest {
  std::string intent, object;
  int64_t seed = 0;
  int samples = 1;
  double fps = 30;         ///< output frame rate
  double seconds = 0;      ///< > 0: retime the 15 key frames to this duration; 0: the data's tempo
  Eigen::VectorXf betas;   ///< (10) body shape; empty: zeros (the template body)
};

/// Where the time of one run went (seconds).
struct SynthTimings {
  double seed_state = 0, model = 0, output = 0;
};

/// A loaded model and body; `run` may be called many times (the Python API keeps one).
class Synthesizer {
 public:
  /// Empty paths: the shipped default model (assets/models/imos_default.npz) and body. Throws
  /// IoError naming the file for a missing, corrupt or foreign checkpoint or body file.
  explicit Synthesizer(const std::string& model_path = "", const std::string& body_path = "");
  ~Synthesizer();
  Synthesizer(const Synthesizer&) = delete;
  Synthesizer& operator=(const Synthesizer&) = delete;

  /// `request.samples` motions. Throws std::invalid_argument with one clear line for an unknown
  /// intent or object (listing the known ones), an object that does not support the intent, an
  /// intent or object the model was not trained on, betas of the wrong length or not finite,
  /// samples < 1, fps or seconds out of range.
  std::vector<Motion> run(const SynthRequest& request, SynthTimings* timings = nullptr) const;

  const std::vector<std::string>& intents() const;  ///< the model's trained vocabulary
  const std::vector<std::string>& objects() const;
  const std::string& model_path() const;
  const std::string& body_path() const;
  const body::BodyModel& body() const;  ///< the loaded body (the glTF export skins it)

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// The shipped default model file (assets/models/imos_default.npz; may not exist in a build
/// that has not trained it).
std::string default_model_path();

}  // namespace imos::synth

#endif  // IMOS_SYNTH_SYNTHESIZE_H_
