// Tests of core/model: the torch twin of the body agrees with body::forward, the rotation
// helpers agree with core/math, steps have the documented shapes for every ablation, and
// checkpoints round-trip and refuse corrupt files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "body/body_model.h"
#include "body/forward.h"
#include "io/npz.h"
#include "math/rotation.h"
#include "model/imos_model.h"
#include "model/tensor_convert.h"
#include "support/random_body.h"

namespace imos::model {
namespace {

namespace fs = std::filesystem;

// A small random SMPL-X-format body written by the test.
body::BodyModel small_body(const fs::path& dir) {
  const std::string p = (dir / "body.npz").string();
  testing_support::random_model_npz(200, 10, false, 3).save(p);
  return body::load_body_model(p);
}

class ModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("imos_model_test_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    body_ = small_body(dir_);
    torch::manual_seed(0);
  }
  void TearDown() override { fs::remove_all(dir_); }
  ImosModel make(ModelConfig c) {
    return ImosModel(c, body_, std::vector<std::string>{"drink", "pass", "lift"}, torch::randn({3, 100}),
                     std::vector<std::string>{"cup", "mug"});
  }
  fs::path dir_;
  body::BodyModel body_;
};

TEST_F(ModelTest, TorchBodyMatchesCoreForward) {
  const int F = 6;
  RowMatrixXf poses(F, 165);
  RowMatrixX3f transl(F, 3);
  std::mt19937 rng(1);
  std::normal_distribution<float> n(0.0f, 0.7f);
  for (int i = 0; i < poses.size(); ++i) poses.data()[i] = n(rng);
  for (int i = 0; i < transl.size(); ++i) transl.data()[i] = n(rng);
  Eigen::VectorXf betas(10);
  for (int i = 0; i < 10; ++i) betas(i) = n(rng);
  body::ForwardOptions o;
  o.compute_vertices = false;
  const body::BodyOutput ref = body::forward(body_, poses, transl, betas, o);
  BodyFk fk(body_);
  const torch::Tensor R = matrix_from_axis_angle(to_tensor(poses, {F, 55, 3}).to(torch::kFloat64)).to(torch::kFloat32);
  const torch::Tensor b = to_tensor(betas).unsqueeze(0).expand({F, 10});
  const torch::Tensor j = fk->forward(R, b, to_tensor(RowMatrixXf(transl)));
  const RowMatrixXf got = to_matrix(j, F);
  EXPECT_LT((got - ref.joints).cwiseAbs().maxCoeff(), 1e-5f);
}

TEST_F(ModelTest, RotationHelpersMatchCoreMath) {
  const torch::Tensor r = torch::randn({50, 3}) * 1.5;
  r[0].zero_();
  const torch::Tensor R = matrix_from_axis_angle(r);
  const torch::Tensor d6 = rot6d_from_matrix(R);
  const torch::Tensor R2 = matrix_from_rot6d(d6 * 3.0);  // decoding normalises
  for (int i = 0; i < 50; ++i) {
    const Eigen::Vector3f ri(r[i][0].item<float>(), r[i][1].item<float>(), r[i][2].item<float>());
    const Eigen::Matrix3f Ri = math::matrix_from_axis_angle<float>(ri);
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(R[i][a][c].item<float>(), Ri(a, c), 1e-5f);
        EXPECT_NEAR(R2[i][a][c].item<float>(), Ri(a, c), 1e-5f);
      }
  }
}

TEST_F(ModelTest, StepShapesForEveryAblation) {
  for (int variant = 0; variant < 4; ++variant) {
    ModelConfig c = ModelConfig::from_preset("compact");
    c.use_attention = variant != 1;
    c.whole_body = variant == 2;
    if (variant == 3) c = ModelConfig::from_preset("paper");
    ImosModel m = make(c);
    const int64_t B = 5;
    StepInput in;
    m->conditions(torch::randn({B, 10}), torch::tensor({0, 1, 2, 0, 1}), torch::tensor({0, 1, 0, 1, 0}), in);
    in.a_past = torch::randn({B, 4, 36});
    in.b_past = torch::randn({B, 4, 96});
    in.o_past = torch::randn({B, 4, 9});
    in.v_past = torch::randn({B, 4, 3});
    in.a_t = torch::randn({B, 36});
    in.o_t = torch::randn({B, 3});
    const StepOutput out = m->step(in, true, true, torch::randn({B, c.arm_latent}), torch::randn({B, c.body_latent}));
    EXPECT_EQ(out.a_t.sizes(), (std::vector<int64_t>{B, 36}));
    EXPECT_EQ(out.b_t.sizes(), (std::vector<int64_t>{B, 96}));
    EXPECT_EQ(out.v_t.sizes(), (std::vector<int64_t>{B, 3}));
    EXPECT_TRUE(torch::isfinite(out.kl_body).item<bool>());
    EXPECT_EQ(out.kl_arm.defined(), !c.whole_body);
    long long params = 0;
    for (auto& p : m->parameters()) params += p.numel();
    if (variant == 3) {
      EXPECT_GT(params, 15'000'000);  // the paper's widths: ~20 M with both modules
      EXPECT_LT(params, 30'000'000);
    }
  }
}

TEST_F(ModelTest, CheckpointRoundTripAndCorruptFiles) {
  ImosModel m = make(ModelConfig::from_preset("compact"));
  m->eval();
  const std::string path = (dir_ / "m.npz").string();
  save_model(m, path);
  ImosModel back = load_model(path, body_);
  EXPECT_EQ(back->intents, (std::vector<std::string>{"drink", "pass", "lift"}));
  EXPECT_EQ(back->objects, (std::vector<std::string>{"cup", "mug"}));
  EXPECT_EQ(back->cfg.preset, "compact");
  auto a = m->named_parameters(), b = back->named_parameters();
  ASSERT_EQ(a.size(), b.size());
  for (auto& kv : a) EXPECT_TRUE(torch::equal(kv.value(), b[kv.key()])) << kv.key();
  EXPECT_TRUE(torch::equal(m->intent_table, back->intent_table));
  // Corrupt: truncated, garbage, missing.
  const std::string trunc = (dir_ / "trunc.npz").string();
  fs::copy_file(path, trunc);
  fs::resize_file(trunc, fs::file_size(trunc) / 2);
  std::ofstream((dir_ / "garbage.npz").string()) << "not a checkpoint";
  for (const std::string p : {trunc, (dir_ / "garbage.npz").string(), (dir_ / "missing.npz").string()}) {
    try {
      load_model(p, body_);
      FAIL() << "expected IoError for " << p;
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find(fs::path(p).filename().string()), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace imos::model
