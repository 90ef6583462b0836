// Options and report of `imos train` (torch-free: the CLI and bindings include this).
#ifndef IMOS_TRAIN_TRAIN_OPTIONS_H_
#define IMOS_TRAIN_TRAIN_OPTIONS_H_

#include <string>

namespace imos::train {

struct TrainOptions {
  std::string data_dir;        ///< holds windows_{train,val}.npz (imos dataset make)
  std::string out;             ///< the trained model file (.npz)
  std::string body_path;       ///< body model for the joint loss (default body when empty)
  std::string preset = "compact";
  std::string text = "glove";  ///< intent encoder: glove | onehot
  bool no_attention = false, whole_body = false;  ///< ablations
  int epochs = 150;
  int batch = 64;
  int micro_batches = 1;         ///< split each rank's share of a batch (gradient accumulation)
  double lr_arm = 1e-3, lr_body = 5e-4;            ///< §6.1 item 21
  double kl_weight = 1e-3, joint_weight = 1.0;
  double clip = 1.0;
  double teacher_fraction = 0.2;  ///< epochs of pure teacher forcing (300 of 1500 in the reference)
  // ReduceLROnPlateau on the epoch training loss.
  double plateau_factor = 0.5, plateau_threshold = 0.01, min_lr = 2e-7;
  int plateau_patience = 5;
  unsigned seed = 4815;
  int threads = 0;               ///< torch intra-op threads (0: all cores)
  std::string checkpoint_dir;    ///< last/best checkpoints + optimizer state (default: out + ".ckpt")
  bool resume = false;           ///< continue from checkpoint_dir
  int max_train_windows = 0;     ///< 0: all (tests use a few)
  // Data parallel (c10d ProcessGroupGloo).
  int world_size = 1, rank = 0;
  std::string master;            ///< "host:port" (TCP store) or "file:PATH" (file store)
  bool quiet = false;
};

struct TrainReport {
  int epochs_run = 0;
  double seconds = 0, samples_per_second = 0;
  double final_train_loss = 0, final_val_loss = 0, final_val_mpjpe_mm = 0;
  long long parameters = 0;
  std::string model_path, log_path;
};

/// Trains the generator; writes options.out, a CSV log and a loss-curve SVG beside it.
/// Throws IoError for missing/bad data, std::invalid_argument for bad options.
TrainReport train(const TrainOptions& options);

}  // namespace imos::train

#endif  // IMOS_TRAIN_TRAIN_OPTIONS_H_
