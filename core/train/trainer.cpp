// The IMoS training loop (imos-method.md §1.9-1.10, with the fixes of §6): autoregressive over
// the 11 steps t = 4..14 of each window with one optimiser step per time step; teacher forcing
// for the first epochs, then the model's own predictions fed back except at t = 9; KL 1e-3,
// L1 rotations + velocities, root velocity, joint positions through the differentiable body.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "body/body_model.h"
#include "io/io_error.h"
#include "model/imos_model.h"
#include "net/model_config.h"
#include "train/distributed.h"
#include "train/intent_table.h"
#include "train/loss_plot.h"
#include "train/train_options.h"
#include "train/window_set.h"

namespace imos::train {

namespace fs = std::filesystem;
using model::kArmDim;
using model::kBodyDim;
using model::kPast;

namespace {

constexpr int kFirstStep = kPast;  // t = 4
constexpr int kUsedJoints = 22;    // joints 0..21 enter the joint loss and MPJPE

// Per-window tensors the loop slices: arms (B,T,36), body (B,T,96), root velocity (B,T,3).
struct Batch {
  torch::Tensor rot6d, arms, body, transl, vel, obj, joints, betas, intent, object;
};

Batch make_batch(const WindowSet& w) {
  Batch b;
  const int64_t B = w.rot6d.size(0), T = w.rot6d.size(1);
  b.rot6d = w.rot6d;
  b.arms = w.rot6d.narrow(2, 16, 6).reshape({B, T, kArmDim});
  b.body = w.rot6d.narrow(2, 0, 16).reshape({B, T, kBodyDim});
  b.transl = w.transl;
  b.vel = torch::zeros_like(w.transl);
  b.vel.narrow(1, 1, T - 1).copy_(w.transl.narrow(1, 1, T - 1) - w.transl.narrow(1, 0, T - 1));
  b.obj = w.obj;
  b.joints = w.joints;
  b.betas = w.betas;
  b.intent = w.intent;
  b.object = w.object;
  return b;
}

struct Losses {
  torch::Tensor total;
  double arm = 0, body = 0, joint = 0, kl = 0;
};

// The autoregressive state of one (micro-)batch: what has been generated so far.
struct Rollout {
  std::vector<torch::Tensor> arms, body, vel;  // per frame (B,36), (B,96), (B,3)
};

torch::Tensor window(const std::vector<torch::Tensor>& frames, int t) {
  return torch::stack({frames[t - 4], frames[t - 3], frames[t - 2], frames[t - 1]}, 1);
}

torch::Tensor gt_window(const torch::Tensor& x, int t) { return x.narrow(1, t - kPast, kPast); }

// Joint positions (B,22,3) for the predicted body 6D and translation, arms and hands from `rot6d_t`.
torch::Tensor predicted_joints(model::ImosModel& m, const torch::Tensor& rot6d_t, const torch::Tensor& arms,
                               const torch::Tensor& body, const torch::Tensor& betas, const torch::Tensor& transl) {
  const int64_t B = rot6d_t.size(0);
  const torch::Tensor full = torch::cat({body.reshape({B, 16, 6}), arms.reshape({B, 6, 6}),
                                         rot6d_t.narrow(1, 22, 33)}, 1);  // (B,55,6)
  return m->fk->forward(model::matrix_from_rot6d(full), betas, transl).narrow(1, 0, kUsedJoints);
}

class Trainer {
 public:
  Trainer(const TrainOptions& o) : opt_(o), dp_(o.world_size, o.rank, o.master) {}

  TrainReport run();

 private:
  Losses step_loss(const Batch& b, Rollout& r, int t, bool teacher, bool posterior);
  double validate(const WindowSet& val, double* mpjpe_mm);
  void save_state(int epoch);
  int load_state();
  void log(const std::string& s) {
    if (!opt_.quiet && dp_.rank() == 0) std::fprintf(stderr, "%s\n", s.c_str());
  }

  TrainOptions opt_;
  DataParallel dp_;
  std::optional<model::ImosModel> model_;
  std::unique_ptr<torch::optim::Adam> optim_;
  std::string ckpt_dir_;
  double best_loss_ = 1e30, plateau_best_ = 1e30;
  int plateau_bad_ = 0;
};

Losses Trainer::step_loss(const Batch& b, Rollout& r, int t, bool teacher, bool posterior) {
  model::ImosModel& m = *model_;
  model::StepInput in;
  m->conditions(b.betas, b.intent, b.object, in);
  // The window fed: ground truth (teacher forcing) or what the model generated (detached).
  in.a_past = teacher ? gt_window(b.arms, t) : window(r.arms, t).detach();
  in.b_past = teacher ? gt_window(b.body, t) : window(r.body, t).detach();
  in.v_past = teacher ? gt_window(b.vel, t) : window(r.vel, t).detach();
  in.o_past = gt_window(b.obj, t);  // the object comes from the data in training
  in.a_t = b.arms.select(1, t);
  in.o_t = b.obj.select(1, t).narrow(1, 0, 3);
  const int64_t B = b.betas.size(0);
  const torch::Tensor eps_a = torch::randn({B, m->cfg.arm_latent});
  const torch::Tensor eps_b = torch::randn({B, m->cfg.body_latent});
  const model::StepOutput out = m->step(in, posterior, /*teacher_arms=*/true, eps_a, eps_b);

  const torch::Tensor a_gt = b.arms.select(1, t), b_gt = b.body.select(1, t), v_gt = b.vel.select(1, t);
  const torch::Tensor a_prev = in.a_past.select(1, kPast - 1), b_prev = in.b_past.select(1, kPast - 1);
  Losses L;
  // L1(x, x_t) + L1(x - x^in_{t-1}, x_t - x_{t-1}) (§1.9), arms and body.
  const torch::Tensor l_arm = torch::l1_loss(out.a_t, a_gt) +
                              torch::l1_loss(out.a_t - a_prev, a_gt - b.arms.select(1, t - 1));
  const torch::Tensor l_body = torch::l1_loss(out.b_t, b_gt) +
                               torch::l1_loss(out.b_t - b_prev, b_gt - b.body.select(1, t - 1)) +
                               torch::l1_loss(out.v_t, v_gt) * model::kVelocityScale;  // in cm, as the network sees it
  // Joint positions with the predicted body and root (arms from the data, as the reference).
  // The root at t-1: from the data, or the last seed frame plus the generated velocities.
  torch::Tensor transl_in = b.transl.select(1, teacher ? t - 1 : kPast - 1);
  if (!teacher)
    for (int k = kPast; k < t; ++k) transl_in = transl_in + r.vel[k];
  const torch::Tensor j_pred = predicted_joints(m, b.rot6d.select(1, t), a_gt, out.b_t, b.betas, transl_in + out.v_t);
  const torch::Tensor l_joint = torch::l1_loss(j_pred, b.joints.select(1, t).narrow(1, 0, kUsedJoints));
  torch::Tensor kl = out.kl_body;
  if (out.kl_arm.defined()) kl = kl + out.kl_arm + out.kl_arm_prior;
  L.total = l_arm + l_body + opt_.joint_weight * l_joint + opt_.kl_weight * kl;
  L.arm = l_arm.item<double>();
  L.body = l_body.item<double>();
  L.joint = l_joint.item<double>();
  L.kl = kl.item<double>();
  r.arms.push_back(out.a_t.detach());
  r.body.push_back(out.b_t.detach());
  r.vel.push_back(out.v_t.detach());
  return L;
}

double Trainer::validate(const WindowSet& val, double* mpjpe_mm) {
  model::ImosModel& m = *model_;
  torch::NoGradGuard g;
  m->eval();
  double loss = 0, err = 0;
  int64_t n = 0;
  const int64_t N = val.size(), B = 256;
  for (int64_t s = 0; s < N; s += B) {
    const Batch b = make_batch(val.select(torch::arange(s, std::min(N, s + B))));
    const int64_t bs = b.betas.size(0), T = b.rot6d.size(1);
    model::StepInput in;
    m->conditions(b.betas, b.intent, b.object, in);
    Rollout r;
    for (int t = 0; t < kPast; ++t) {
      r.arms.push_back(b.arms.select(1, t));
      r.body.push_back(b.body.select(1, t));
      r.vel.push_back(b.vel.select(1, t));
    }
    torch::Tensor transl = b.transl.select(1, kPast - 1);
    for (int t = kFirstStep; t < T; ++t) {
      in.a_past = window(r.arms, t);
      in.b_past = window(r.body, t);
      in.v_past = window(r.vel, t);
      in.o_past = gt_window(b.obj, t);
      // The latent means: a deterministic validation figure.
      const model::StepOutput out = m->step(in, false, false, torch::zeros({bs, m->cfg.arm_latent}),
                                            torch::zeros({bs, m->cfg.body_latent}));
      r.arms.push_back(out.a_t);
      r.body.push_back(out.b_t);
      r.vel.push_back(out.v_t);
      transl = transl + out.v_t;
      loss += (torch::l1_loss(out.a_t, b.arms.select(1, t)) + torch::l1_loss(out.b_t, b.body.select(1, t)))
                  .item<double>() * bs;
      const torch::Tensor j = predicted_joints(m, b.rot6d.select(1, t), out.a_t, out.b_t, b.betas, transl);
      err += (j - b.joints.select(1, t).narrow(1, 0, kUsedJoints)).norm(2, -1).mean().item<double>() * bs;
      n += bs;
    }
  }
  m->train();
  *mpjpe_mm = n ? 1000.0 * err / n : 0.0;
  return n ? loss / n : 0.0;
}

void Trainer::save_state(int epoch) {
  if (dp_.rank() != 0) return;
  fs::create_directories(ckpt_dir_);
  model::save_model(*model_, ckpt_dir_ + "/last.npz");
  torch::save(*optim_, ckpt_dir_ + "/last.optim");
  std::ofstream(ckpt_dir_ + "/state.txt") << epoch << " " << best_loss_ << " " << plateau_best_ << " " << plateau_bad_ << "\n";
}

int Trainer::load_state() {
  const std::string state = ckpt_dir_ + "/state.txt";
  std::ifstream f(state);
  int epoch = 0;
  if (!(f >> epoch >> best_loss_ >> plateau_best_ >> plateau_bad_))
    throw IoError(state + ": cannot resume (no checkpoint state; train without --resume first)");
  // Weights through the checked loader, then copied into the live model.
  const body::BodyModel bm = body::load_body_model(opt_.body_path.empty() ? body::default_body_path() : opt_.body_path);
  model::ImosModel saved = model::load_model(ckpt_dir_ + "/last.npz", bm);
  {
    torch::NoGradGuard g;
    auto dst = (*model_)->named_parameters(), src = saved->named_parameters();
    for (auto& kv : src) dst[kv.key()].copy_(kv.value());
    auto dbuf = (*model_)->named_buffers(), sbuf = saved->named_buffers();
    for (auto& kv : sbuf) dbuf[kv.key()].copy_(kv.value());
  }
  torch::load(*optim_, ckpt_dir_ + "/last.optim");
  return epoch;
}

TrainReport Trainer::run() {
  const auto t0 = std::chrono::steady_clock::now();
  if (opt_.out.empty()) throw std::invalid_argument("--out: the model file to write is required");
  if (opt_.epochs < 1 || opt_.batch < 1) throw std::invalid_argument("--epochs and --batch must be positive");
  if (opt_.micro_batches < 1 || opt_.batch % (opt_.world_size * opt_.micro_batches) != 0)
    throw std::invalid_argument("--batch must be a multiple of world size x micro-batches");
  torch::set_num_threads(opt_.threads > 0 ? opt_.threads : std::max(1, int(std::thread::hardware_concurrency()) / opt_.world_size));
  torch::manual_seed(opt_.seed);
  ckpt_dir_ = opt_.checkpoint_dir.empty() ? opt_.out + ".ckpt" : opt_.checkpoint_dir;

  const std::string train_path = opt_.data_dir + "/windows_train.npz", val_path = opt_.data_dir + "/windows_val.npz";
  WindowSet train = load_windows(train_path);
  if (train.size() < opt_.batch)
    throw IoError(train_path + ": key 'rot6d': " + std::to_string(train.size()) + " windows, fewer than one batch of " +
                  std::to_string(opt_.batch));
  if (opt_.max_train_windows > 0 && train.size() > opt_.max_train_windows)
    train = train.select(torch::arange(opt_.max_train_windows));
  std::optional<WindowSet> val;
  if (fs::exists(val_path)) val = load_windows(val_path);

  model::ModelConfig cfg = model::ModelConfig::from_preset(opt_.preset);
  cfg.use_attention = !opt_.no_attention;
  cfg.whole_body = opt_.whole_body;
  cfg.onehot_intent = opt_.text == "onehot";
  const body::BodyModel bm = body::load_body_model(opt_.body_path.empty() ? body::default_body_path() : opt_.body_path);
  model_.emplace(cfg, bm, train.intents, intent_table(opt_.text, train.intents), train.objects);
  model::ImosModel& m = *model_;
  m->train();
  dp_.broadcast(*m);

  // Two parameter groups: arms 1e-3, body 5e-4 (the reference checkpoints' rates).
  std::vector<torch::optim::OptimizerParamGroup> groups;
  if (m->arm)
    groups.emplace_back(m->arm->parameters(), std::make_unique<torch::optim::AdamOptions>(opt_.lr_arm));
  groups.emplace_back(m->body->parameters(), std::make_unique<torch::optim::AdamOptions>(opt_.lr_body));
  optim_ = std::make_unique<torch::optim::Adam>(groups, torch::optim::AdamOptions(opt_.lr_body));

  int start_epoch = 0;
  if (opt_.resume) start_epoch = load_state();
  long long params = 0;
  for (const auto& p : m->parameters()) params += p.numel();

  const std::string log_path = opt_.out + ".csv";
  std::ofstream csv;
  if (dp_.rank() == 0) {
    csv.open(log_path, opt_.resume ? std::ios::app : std::ios::trunc);
    if (!opt_.resume) csv << "epoch,train_loss,arm,body,joint,kl,val_loss,val_mpjpe_mm,lr_body,seconds,samples_per_s\n";
  }
  log("imos train: " + std::to_string(train.size()) + " windows, " + std::to_string(params) + " parameters (" +
      cfg.preset + "), " + std::to_string(opt_.epochs) + " epochs, world size " + std::to_string(dp_.world_size()));

  const int W = dp_.world_size(), T = static_cast<int>(train.rot6d.size(1));
  const int64_t batches = train.size() / opt_.batch;
  const int teacher_epochs = static_cast<int>(std::lround(opt_.teacher_fraction * opt_.epochs));
  TrainReport rep;
  rep.parameters = params;
  const bool tty = isatty(2);
  double samples = 0, train_seconds = 0;
  std::vector<EpochPoint> curve;  // this run's epochs, for the loss-curve SVG
  for (int epoch = start_epoch; epoch < opt_.epochs; ++epoch) {
    const auto e0 = std::chrono::steady_clock::now();
    // The same permutation on every rank; each rank takes its slice of every batch.
    torch::manual_seed(opt_.seed + 7919 * epoch);
    const torch::Tensor perm = torch::randperm(train.size());
    double sum = 0, sarm = 0, sbody = 0, sjoint = 0, skl = 0;
    int64_t count = 0;
    const bool teacher_epoch = epoch < teacher_epochs;
    for (int64_t bi = 0; bi < batches; ++bi) {
      // This rank's share of the batch, in `M` micro-batches: W ranks x M micro-batches of
      // batch/(W M) windows each. One process with M = 2 computes exactly what two processes
      // with M = 1 do (the data-parallel test relies on it).
      const int M = opt_.micro_batches, G = W * M;
      const int64_t per_micro = opt_.batch / G;
      std::vector<Batch> mb;
      std::vector<Rollout> ro(M);
      for (int k = 0; k < M; ++k) {
        const int64_t g = dp_.rank() * M + k;
        mb.push_back(make_batch(train.select(perm.narrow(0, bi * opt_.batch + g * per_micro, per_micro))));
        for (int t = 0; t < kPast; ++t) {
          ro[k].arms.push_back(mb[k].arms.select(1, t));
          ro[k].body.push_back(mb[k].body.select(1, t));
          ro[k].vel.push_back(mb[k].vel.select(1, t));
        }
      }
      for (int t = kFirstStep; t < T; ++t) {
        const bool teacher = teacher_epoch || t == 9;
        optim_->zero_grad();
        for (int k = 0; k < M; ++k) {
          // One RNG stream per (epoch, batch, step, global micro-batch).
          const uint64_t g = dp_.rank() * M + k;
          torch::manual_seed(opt_.seed + 1000003ull * (epoch * 131071ull + bi * 17ull + t) + 7ull * g);
          const bool posterior = torch::rand({1}).item<float>() < 0.5f;
          Losses L = step_loss(mb[k], ro[k], t, teacher, posterior);
          (L.total / M).backward();
          sum += L.total.item<double>() / M;
          sarm += L.arm / M, sbody += L.body / M, sjoint += L.joint / M, skl += L.kl / M;
        }
        dp_.average_gradients(*m);
        torch::nn::utils::clip_grad_norm_(m->parameters(), opt_.clip);
        optim_->step();
        ++count;
        samples += opt_.batch;
      }
      if (tty && !opt_.quiet && dp_.rank() == 0) {
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double done = (epoch - start_epoch) + double(bi + 1) / batches;
        const double eta = el / done * (opt_.epochs - start_epoch - done);
        std::fprintf(stderr, "\r  epoch %d/%d [%3d%%] loss %.4f  ETA %4.0f s   ", epoch + 1, opt_.epochs,
                     int(100.0 * (bi + 1) / batches), sum / count, eta);
      }
    }
    const double train_loss = dp_.mean(sum / count);
    double val_loss = 0, mpjpe = 0;
    if (val) val_loss = validate(*val, &mpjpe);
    const double es = std::chrono::duration<double>(std::chrono::steady_clock::now() - e0).count();
    train_seconds += es;
    // ReduceLROnPlateau on the training loss (relative threshold).
    if (train_loss < plateau_best_ * (1 - opt_.plateau_threshold)) {
      plateau_best_ = train_loss;
      plateau_bad_ = 0;
    } else if (++plateau_bad_ > opt_.plateau_patience) {
      for (auto& g : optim_->param_groups()) {
        auto& o = static_cast<torch::optim::AdamOptions&>(g.options());
        o.lr(std::max(opt_.min_lr, o.lr() * opt_.plateau_factor));
      }
      plateau_bad_ = 0;
    }
    const double lr = static_cast<torch::optim::AdamOptions&>(optim_->param_groups().back().options()).lr();
    if (dp_.rank() == 0) {
      csv << epoch + 1 << "," << train_loss << "," << sarm / count << "," << sbody / count << "," << sjoint / count << ","
          << skl / count << "," << val_loss << "," << mpjpe << "," << lr << "," << es << "," << samples / train_seconds << "\n";
      csv.flush();
      curve.push_back({epoch + 1, train_loss, val_loss, mpjpe, teacher_epoch});
      write_loss_plot(opt_.out + ".svg", curve,
                      "imos train: " + cfg.preset + ", " + std::to_string(train.size()) + " windows (shaded: teacher forcing)");
    }
    if (tty && !opt_.quiet && dp_.rank() == 0) std::fprintf(stderr, "\r");
    char line[256];
    std::snprintf(line, sizeof line, "  epoch %3d/%d  train %.4f  val %.4f  val MPJPE %.1f mm  lr %.2g  %.1f s%s",
                  epoch + 1, opt_.epochs, train_loss, val_loss, mpjpe, lr, es, teacher_epoch ? "  (teacher forcing)" : "");
    log(line);
    const double score = val ? val_loss : train_loss;
    if (dp_.rank() == 0 && score < best_loss_ && epoch + 1 > teacher_epochs) {
      best_loss_ = score;
      fs::create_directories(ckpt_dir_);
      model::save_model(m, ckpt_dir_ + "/best.npz");
    }
    save_state(epoch + 1);
    rep.final_train_loss = train_loss;
    rep.final_val_loss = val_loss;
    rep.final_val_mpjpe_mm = mpjpe;
    rep.epochs_run = epoch + 1 - start_epoch;
  }
  if (dp_.rank() == 0) model::save_model(m, opt_.out);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep.samples_per_second = train_seconds > 0 ? samples / train_seconds : 0;
  rep.model_path = opt_.out;
  rep.log_path = log_path;
  return rep;
}

}  // namespace

TrainReport train(const TrainOptions& options) { return Trainer(options).run(); }

}  // namespace imos::train
