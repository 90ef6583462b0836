// The torch-free forward pass (core/net) against the libtorch model it was trained as: the same
// checkpoint gives the same conditions and steps for every ablation, and the model file's
// problems (NaN, a missing or misshaped weight, a foreign format) are reported by file and key.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "io/io_error.h"
#include "io/npz.h"
#include "model/imos_model.h"
#include "model/tensor_convert.h"
#include "net/checkpoint.h"
#include "net/network.h"
#include "support/random_body.h"

namespace imos::model {
namespace {

namespace fs = std::filesystem;

class NetworkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("imos_network_test_" + std::to_string(getpid()));
    fs::create_directories(dir_);
    const std::string p = (dir_ / "body.npz").string();
    testing_support::random_model_npz(200, 10, false, 3).save(p);
    body_ = body::load_body_model(p);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // A model with random weights (larger than the N(0,0.02) init, so that every layer matters),
  // written to a file.
  std::string write_model(const ModelConfig& c, const std::string& name) {
    torch::manual_seed(3);
    ImosModel m(c, body_, std::vector<std::string>{"drink", "pass", "lift"}, torch::randn({3, c.onehot_intent ? 29 : 100}),
                std::vector<std::string>{"cup", "mug", "bowl"});
    {
      torch::NoGradGuard g;
      for (auto& p : m->parameters()) p.normal_(0.0, 0.15);
    }
    m->eval();
    const std::string path = (dir_ / name).string();
    save_model(m, path);
    return path;
  }

  fs::path dir_;
  body::BodyModel body_;
};

// Random 6D rotations (K, 6n) from random matrices.
torch::Tensor random_rot6d(int64_t K, int64_t joints) {
  return rot6d_from_matrix(matrix_from_rot6d(torch::randn({K, joints, 6}))).reshape({K, joints * 6});
}

TEST_F(NetworkTest, StepsMatchTheTorchModelForEveryAblation) {
  struct Variant {
    const char* name;
    bool attention, whole_body, onehot;
  };
  for (const Variant v : {Variant{"full", true, false, false}, Variant{"no-attention", false, false, false},
                          Variant{"whole-body", true, true, false}, Variant{"onehot", true, false, true}}) {
    SCOPED_TRACE(v.name);
    ModelConfig c = ModelConfig::from_preset("compact");
    c.use_attention = v.attention;
    c.whole_body = v.whole_body;
    c.onehot_intent = v.onehot;
    const std::string path = write_model(c, std::string(v.name) + ".npz");
    ImosModel tm = load_model(path, body_);
    const net::Network nn(net::read_checkpoint(path));

    const int64_t K = 3;
    torch::manual_seed(11);
    const torch::Tensor betas = torch::randn({K, 10}), intent = torch::tensor({0, 2, 1}), object = torch::tensor({1, 0, 2});
    StepInput in;
    in.a_past = random_rot6d(K * kPast, 6).reshape({K, kPast, kArmDim});
    in.b_past = random_rot6d(K * kPast, 16).reshape({K, kPast, kBodyDim});
    in.o_past = torch::cat({0.3 * torch::randn({K, kPast, 3}), random_rot6d(K * kPast, 1).reshape({K, kPast, 6})}, 2);
    in.v_past = 0.01 * torch::randn({K, kPast, 3});
    const torch::Tensor ea = torch::randn({K, c.arm_latent}), eb = torch::randn({K, c.body_latent});
    torch::NoGradGuard g;
    tm->conditions(betas, intent, object, in);
    const StepOutput ref = tm->step(in, /*posterior=*/false, /*teacher_arms=*/false, ea, eb);

    const net::Conditions nc = nn.conditions(to_matrix(betas, K), {0, 2, 1}, {1, 0, 2});
    if (!c.whole_body) EXPECT_LT((nc.arm - to_matrix(in.arm_cond, K)).cwiseAbs().maxCoeff(), 1e-4f);
    EXPECT_LT((nc.body - to_matrix(in.body_cond, K)).cwiseAbs().maxCoeff(), 1e-4f);
    const net::PastWindow past{to_matrix(in.a_past, K), to_matrix(in.b_past, K), to_matrix(in.o_past, K),
                               to_matrix(in.v_past, K)};
    const net::StepResult out = nn.step(nc, past, to_matrix(ea, K), to_matrix(eb, K));
    EXPECT_LT((out.arms - to_matrix(ref.a_t, K)).cwiseAbs().maxCoeff(), 1e-4f);
    EXPECT_LT((out.body - to_matrix(ref.b_t, K)).cwiseAbs().maxCoeff(), 1e-4f);
    EXPECT_LT((out.root_velocity - to_matrix(ref.v_t, K)).cwiseAbs().maxCoeff(), 1e-6f);
    // The step moved: a test of equal zeros would pass with any wiring.
    EXPECT_GT((out.body - to_matrix(in.b_past.select(1, kPast - 1), K)).cwiseAbs().maxCoeff(), 1e-2f);
    EXPECT_GT(out.root_velocity.cwiseAbs().maxCoeff(), 1e-4f);
  }
}

// Rewrites one key of a model file.
void edit(const std::string& path, const std::string& key, io::NpyArray a) {
  io::Npz z = io::Npz::load(path);
  z.set(key, std::move(a));
  z.save(path, false);
}

std::string error_of(const std::string& path) {
  try {
    net::read_checkpoint(path);
    const net::Network n(net::read_checkpoint(path));
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

TEST_F(NetworkTest, BadModelFilesNameTheFileAndKey) {
  const std::string good = write_model(ModelConfig::from_preset("compact"), "good.npz");
  EXPECT_EQ(error_of(good), "");
  const std::string w = "weights/body.dec_rb2.fc2.weight";
  const io::NpyArray orig = io::Npz::load(good).at(w);

  const std::string nan = (dir_ / "nan.npz").string();
  fs::copy_file(good, nan);
  std::vector<float> v = orig.to_vector<float>();
  v[5] = std::nanf("");
  edit(nan, w, io::NpyArray::from_float32(orig.shape, v.data()));
  EXPECT_NE(error_of(nan).find("nan.npz: key '" + w + "': contains NaN"), std::string::npos) << error_of(nan);

  const std::string shape = (dir_ / "shape.npz").string();
  fs::copy_file(good, shape);
  const std::vector<float> finite = orig.to_vector<float>();
  edit(shape, w, io::NpyArray::from_float32({orig.shape[0] - 1, orig.shape[1]}, finite.data()));
  EXPECT_NE(error_of(shape).find("shape.npz: key '" + w + "': expected ("), std::string::npos) << error_of(shape);

  const std::string format = (dir_ / "format.npz").string();
  fs::copy_file(good, format);
  edit(format, "format", io::NpyArray::from_string("imos-model-1"));
  EXPECT_NE(error_of(format).find("format.npz: key 'format': 'imos-model-1' is not supported"), std::string::npos)
      << error_of(format);

  const std::string motion = (dir_ / "motion.npz").string();  // an npz, but not a model
  io::Npz z;
  z.set("poses", io::NpyArray::from_float32({1, 3}, finite.data()));
  z.save(motion);
  EXPECT_NE(error_of(motion).find("motion.npz: not an imos model file (missing key 'format')"), std::string::npos)
      << error_of(motion);

  // The torch loader reports the same way, and refuses a weight the config does not use.
  const std::string extra = (dir_ / "extra.npz").string();
  fs::copy_file(good, extra);
  edit(extra, "weights/body.unused", io::NpyArray::from_float32({1, 3}, finite.data()));
  try {
    load_model(extra, body_);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("extra.npz: holds"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace imos::model
