#include "synth/synthesize.h"

#include <array>
#include <chrono>
#include <cmath>
#include <future>
#include <random>
#include <stdexcept>

#include "body/body_model.h"
#include "data/choreographer.h"
#include "data/ik.h"
#include "data/windows.h"
#include "io/assets.h"
#include "io/motion_resample.h"
#include "math/parallel_for.h"
#include "math/rotation.h"
#include "net/checkpoint.h"
#include "net/network.h"
#include "objects/catalog.h"

namespace imos::synth {

using net::kArmDim;
using net::kBodyDim;
using net::kObjDim;
using net::kPast;

namespace {

constexpr int kLeftWrist = 20, kRightWrist = 21;
// Training subjects (IMoS's split: s2..s9) lend the initial state their style.
const char* const kSeedSubjects[] = {"s2", "s3", "s4", "s5", "s6", "s7", "s8", "s9"};
// The dataset seed of the default dataset: seed s with take 1 starts from a training take.
constexpr uint64_t kDatasetSeed = 0;
constexpr double kSeedFps = 30;

using Mat3 = Eigen::Matrix3f;
using Vec3 = Eigen::Vector3f;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Global rotation and position of joint `j` for local rotations `R` (55), rest joints and root
/// translation: data::forward_joints, the joint part of body::forward.
void joint_transform(const std::array<int, kNumJoints>& parents, const RowMatrixX3f& rest,
                     const data::JointRotations& R, const Vec3& transl, int j, Mat3* G, Vec3* p) {
  const data::JointFrame f = data::forward_joints(rest, parents, R, transl.cast<double>());
  *G = f.R[j].cast<float>();
  *p = f.p[j].cast<float>();
}

data::JointRotations matrices_of(const float* rot6d_55) {
  const Eigen::Map<const RowMatrixX6f> d(rot6d_55, kNumJoints, 6);
  const RowMatrixX9f M = math::matrices_from_rot6d(d);
  data::JointRotations R;
  for (int j = 0; j < kNumJoints; ++j)
    R[j] = Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(M.row(j).data()).cast<double>();
  return R;
}

data::JointRotations matrices_of_axis_angles(const float* aa_55) {
  data::JointRotations R;
  for (int j = 0; j < kNumJoints; ++j)
    R[j] = math::matrix_from_axis_angle<double>(Eigen::Vector3d(aa_55[3 * j], aa_55[3 * j + 1], aa_55[3 * j + 2]));
  return R;
}

/// One sample's initial state and what stays fixed while it is generated.
struct SeedState {
  data::Window window;
  int wrist = kRightWrist;   // the holding hand's wrist joint
  Mat3 obj_in_wrist_R;       // object pose in the wrist frame at the last seed frame
  Vec3 obj_in_wrist_p;
  RowMatrixX3f rest;         // (55,3) rest joints of the requested shape
};

std::string known_list(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

std::string default_model_path() { return io::asset_path("models/imos_default.npz"); }

struct Synthesizer::Impl {
  std::string model_path, body_path;
  body::BodyModel body;
  std::unique_ptr<net::Network> net;
  std::unique_ptr<data::Choreographer> choreographer;
};

Synthesizer::Synthesizer(const std::string& model_path, const std::string& body_path) : impl_(new Impl) {
  impl_->model_path = model_path.empty() ? default_model_path() : model_path;
  impl_->body_path = body_path.empty() ? body::default_body_path() : body_path;
  // The model file (20 MB) and the body file are read at the same time: reading either is
  // mostly page faults and copies, one core each.
  std::future<net::Checkpoint> checkpoint =
      std::async(std::launch::async, [path = impl_->model_path] { return net::read_checkpoint(path); });
  try {
    impl_->body = body::load_body_model(impl_->body_path);
  } catch (...) {
    checkpoint.wait();
    throw;
  }
  impl_->net = std::make_unique<net::Network>(checkpoint.get());
  // The initial state only needs the first 4 key frames of a take: 30 fps keeps the key-frame
  // spacing of the 120 fps training data within a frame and costs a quarter of the solves.
  data::ChoreographerOptions co;
  co.fps = kSeedFps;
  impl_->choreographer = std::make_unique<data::Choreographer>(impl_->body, co);
}

Synthesizer::~Synthesizer() = default;

const std::vector<std::string>& Synthesizer::intents() const { return impl_->net->intents(); }
const std::vector<std::string>& Synthesizer::objects() const { return impl_->net->objects(); }
const std::string& Synthesizer::model_path() const { return impl_->model_path; }
const std::string& Synthesizer::body_path() const { return impl_->body_path; }
const body::BodyModel& Synthesizer::body() const { return impl_->body; }

std::vector<Motion> Synthesizer::run(const SynthRequest& rq, SynthTimings* timings) const {
  const net::Network& net = *impl_->net;
  // ---- Validate: one clear line per problem.
  objects::intent_index(rq.intent);  // unknown intent: lists the known ones
  objects::find_object(rq.object);   // unknown object: lists the known ones
  if (!objects::supports(rq.object, rq.intent))
    throw std::invalid_argument("object '" + rq.object + "' does not support intent '" + rq.intent +
                                "' (it supports: " + known_list(objects::find_object(rq.object).intents) + ")");
  const int intent_idx = net.index_of_intent(rq.intent), object_idx = net.index_of_object(rq.object);
  if (intent_idx < 0)
    throw std::invalid_argument(impl_->model_path + ": the model was not trained on intent '" + rq.intent + "'");
  if (object_idx < 0)
    throw std::invalid_argument(impl_->model_path + ": the model was not trained on object '" + rq.object + "'");
  Eigen::VectorXf betas = rq.betas.size() ? rq.betas : Eigen::VectorXf::Zero(kNumBetas);
  if (betas.size() != kNumBetas)
    throw std::invalid_argument("betas: expected " + std::to_string(kNumBetas) + " values, got " + std::to_string(betas.size()));
  if (!betas.allFinite()) throw std::invalid_argument("betas: not finite");
  if (rq.samples < 1 || rq.samples > 256) throw std::invalid_argument("samples: expected 1..256, got " + std::to_string(rq.samples));
  if (!(rq.fps >= 1 && rq.fps <= 1000)) throw std::invalid_argument("fps: expected 1..1000, got " + std::to_string(rq.fps));
  if (!(rq.seconds >= 0 && rq.seconds <= 600))
    throw std::invalid_argument("seconds: expected 0 (the data's tempo) or up to 600, got " + std::to_string(rq.seconds));

  const int K = rq.samples;
  const auto t0 = std::chrono::steady_clock::now();

  // ---- 1. Initial states (one choreographer take per sample, in parallel).
  std::vector<SeedState> seeds(K);
  std::vector<std::string> errors(K);
  const RowMatrixX3f rest = body::rest_joints(impl_->body, betas);
  math::parallel_for(K, [&](int64_t b, int64_t e) {
    for (int64_t k = b; k < e; ++k) {
      try {
        const int64_t s = rq.seed + k;
        data::TakeSpec spec;
        spec.subject = kSeedSubjects[((s % 8) + 8) % 8];
        spec.object = rq.object;
        spec.intent = rq.intent;
        spec.take = static_cast<int>(std::abs(s / 8)) + 1;
        spec.seed = kDatasetSeed;
        spec.betas = betas;
        data::WindowResult wr = data::make_window(*impl_->choreographer, spec, kPast);
        if (!wr.ok) throw std::runtime_error("the initial state take " + data::sequence_name(spec) + " gave no window: " + wr.reason);
        SeedState& st = seeds[k];
        st.window = std::move(wr.window);
        st.rest = rest;
        const auto c = st.window.contact.row(kPast - 1);
        st.wrist = c(1) > 0.5f || c(0) < 0.5f ? kRightWrist : kLeftWrist;
        const auto R = matrices_of(st.window.rot6d.row(kPast - 1).data());
        Mat3 G;
        Vec3 p;
        joint_transform(impl_->body.parents, rest, R, st.window.transl.row(kPast - 1).transpose(), st.wrist, &G, &p);
        const Mat3 Ro = math::matrix_from_rot6d<float>(st.window.object_rot6d.row(kPast - 1).transpose());
        st.obj_in_wrist_R = G.transpose() * Ro;
        st.obj_in_wrist_p = G.transpose() * (Vec3(st.window.object_transl.row(kPast - 1).transpose()) - p);
      } catch (const std::exception& ex) {
        errors[k] = ex.what();
      }
    }
  });
  for (const auto& e : errors)
    if (!e.empty()) throw std::runtime_error(e);
  const double t_seed = seconds_since(t0);

  // ---- 2. Autoregression over key frames t = 4..14, batched over the K samples.
  const auto t1 = std::chrono::steady_clock::now();
  const int T = net::kWindow;
  // Per sample k, key frame t: the 55-joint 6D, root and object (window frame), and the
  // network's view of them, one row per sample and key frame at column t * width.
  std::vector<RowMatrixXf> rot(K, RowMatrixXf(T, 6 * kNumJoints));
  std::vector<RowMatrixX3f> transl(K, RowMatrixX3f(T, 3));
  std::vector<RowMatrixX9f> objR(K, RowMatrixX9f(T, 9));
  std::vector<RowMatrixX3f> objp(K, RowMatrixX3f(T, 3));
  RowMatrixXf A = RowMatrixXf::Zero(K, T * kArmDim), B = RowMatrixXf::Zero(K, T * kBodyDim),
              V = RowMatrixXf::Zero(K, T * 3), O = RowMatrixXf::Zero(K, T * kObjDim);
  for (int k = 0; k < K; ++k) {
    const data::Window& w = seeds[k].window;
    for (int t = 0; t < kPast; ++t) {
      rot[k].row(t) = w.rot6d.row(t);
      transl[k].row(t) = w.transl.row(t);
      B.block(k, t * kBodyDim, 1, kBodyDim) = w.rot6d.block(t, 0, 1, kBodyDim);  // joints 0..15
      A.block(k, t * kArmDim, 1, kArmDim) = w.rot6d.block(t, kBodyDim, 1, kArmDim);  // joints 16..21
      if (t > 0) V.block(k, t * 3, 1, 3) = w.transl.row(t) - w.transl.row(t - 1);
      O.block(k, t * kObjDim, 1, 3) = w.object_transl.row(t);
      O.block(k, t * kObjDim + 3, 1, 6) = w.object_rot6d.row(t);
      objR[k].row(t) = math::matrices_from_rot6d(RowMatrixX6f(w.object_rot6d.row(t))).row(0);
      objp[k].row(t) = w.object_transl.row(t);
    }
  }
  const net::Conditions cond = net.conditions(betas.transpose().replicate(K, 1), std::vector<int>(K, intent_idx),
                                              std::vector<int>(K, object_idx));
  // Noise: one stream per sample (seed + k), so a sample does not depend on its batch.
  std::vector<std::mt19937_64> rng;
  for (int k = 0; k < K; ++k) rng.emplace_back(static_cast<uint64_t>(rq.seed + k) * 0x9E3779B97F4A7C15ull + 0x1205);
  std::normal_distribution<float> normal(0.f, 1.f);
  const int za = net.config().arm_latent, zb = net.config().body_latent;
  RowMatrixXf ea(K, za), eb(K, zb);
  for (int t = kPast; t < T; ++t) {
    const int first = t - kPast;
    const net::PastWindow past{A.middleCols(first * kArmDim, kPast * kArmDim), B.middleCols(first * kBodyDim, kPast * kBodyDim),
                               O.middleCols(first * kObjDim, kPast * kObjDim), V.middleCols(first * 3, kPast * 3)};
    for (int k = 0; k < K; ++k) {
      for (int i = 0; i < za; ++i) ea(k, i) = normal(rng[k]);
      for (int i = 0; i < zb; ++i) eb(k, i) = normal(rng[k]);
    }
    const net::StepResult out = net.step(cond, past, ea, eb);
    A.middleCols(t * kArmDim, kArmDim) = out.arms;
    B.middleCols(t * kBodyDim, kBodyDim) = out.body;
    V.middleCols(t * 3, 3) = out.root_velocity;
    for (int k = 0; k < K; ++k) {
      SeedState& st = seeds[k];
      // 55 joints: body 0..15 and arms 16..21 generated; jaw, eyes, fingers keep the grasp.
      rot[k].row(t) = rot[k].row(kPast - 1);
      rot[k].block(t, 0, 1, kBodyDim) = out.body.row(k);
      rot[k].block(t, kBodyDim, 1, kArmDim) = out.arms.row(k);
      transl[k].row(t) = transl[k].row(t - 1) + out.root_velocity.row(k);
      Mat3 G;
      Vec3 p;
      joint_transform(impl_->body.parents, st.rest, matrices_of(rot[k].row(t).data()), transl[k].row(t).transpose(), st.wrist,
                      &G, &p);
      const Mat3 Ro = G * st.obj_in_wrist_R;
      const Vec3 po = G * st.obj_in_wrist_p + p;
      objR[k].row(t) = Eigen::Map<const Eigen::RowVectorXf>(Eigen::Matrix<float, 3, 3, Eigen::RowMajor>(Ro).data(), 9);
      objp[k].row(t) = po.transpose();
      O.block(k, t * kObjDim, 1, 3) = po.transpose();
      O.block(k, t * kObjDim + 3, 1, 6) = math::rot6d_from_matrix<float>(Ro).transpose();
    }
  }
  const double t_model = seconds_since(t1);

  // ---- 3. Motions: key frames in the world, resampled, the object re-attached.
  const auto t2 = std::chrono::steady_clock::now();
  std::vector<Motion> motions(K);
  for (int k = 0; k < K; ++k) {
    const SeedState& st = seeds[k];
    const data::Window& w = st.window;
    Motion key = Motion::zeros(T);
    const Eigen::Map<const RowMatrixX6f> r6(rot[k].data(), static_cast<Eigen::Index>(T) * kNumJoints, 6);
    const RowMatrixX3f aa = math::axis_angles_from_rot6d(r6);
    key.poses = Eigen::Map<const RowMatrixXf>(aa.data(), T, 3 * kNumJoints);
    key.transl = transl[k].rowwise() + w.origin.transpose();
    key.object_rotation = objR[k];
    key.object_translation = objp[k].rowwise() + w.origin.transpose();
    for (int t = 0; t < T; ++t) key.contact.row(t) = w.contact.row(kPast - 1).cast<uint8_t>();
    key.fps = w.fps;
    key.betas = betas;
    key.intent = rq.intent;
    key.object_name = rq.object;
    key.seed = rq.seed + k;
    Motion m = resample_motion(key, rq.fps, rq.seconds);
    // The object follows the resampled wrist exactly (interpolating it separately would let it
    // slide in the hand between key frames).
    for (int f = 0; f < m.num_frames(); ++f) {
      Mat3 G;
      Vec3 p;
      joint_transform(impl_->body.parents, st.rest, matrices_of_axis_angles(m.poses.row(f).data()), m.transl.row(f).transpose(),
                      st.wrist, &G, &p);
      const Eigen::Matrix<float, 3, 3, Eigen::RowMajor> Ro = G * st.obj_in_wrist_R;
      m.object_rotation.row(f) = Eigen::Map<const Eigen::RowVectorXf>(Ro.data(), 9);
      m.object_translation.row(f) = (G * st.obj_in_wrist_p + p).transpose();
    }
    m.validate("synthesized motion");
    motions[k] = std::move(m);
  }
  if (timings) {
    timings->seed_state = t_seed;
    timings->model = t_model;
    timings->output = seconds_since(t2);
  }
  return motions;
}

}  // namespace imos::synth
