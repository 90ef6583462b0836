// Tests of core/train on small random windows: training runs and logs, resumes, refuses bad
// options, and data-parallel training over c10d on loopback (2 processes) reaches the same
// weights as one process given both halves of every batch.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "body/body_model.h"
#include "io/npz.h"
#include "model/imos_model.h"
#include "support/random_body.h"
#include "train/train_options.h"

namespace imos::train {
namespace {

namespace fs = std::filesystem;

void write_windows(const std::string& path, int N, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0f, 1.0f);
  const int T = 15;
  std::vector<float> rot(N * T * 55 * 6), tr(N * T * 3), ot(N * T * 3), orot(N * T * 6), j(N * T * 55 * 3), b(N * 10);
  // Identity-ish rotations (first two rows of I) plus noise, a slow drift in translation.
  for (int i = 0; i < N * T * 55; ++i) {
    const float d[6] = {1, 0, 0, 0, 1, 0};
    for (int k = 0; k < 6; ++k) rot[i * 6 + k] = d[k] + 0.1f * n(rng);
  }
  for (int i = 0; i < N * T; ++i) {
    const float d[6] = {1, 0, 0, 0, 1, 0};
    for (int k = 0; k < 6; ++k) orot[i * 6 + k] = d[k];
  }
  for (auto& x : tr) x = 0.01f * n(rng);
  for (auto& x : ot) x = 0.3f * n(rng);
  for (auto& x : j) x = 0.5f * n(rng);
  for (auto& x : b) x = n(rng);
  std::vector<int64_t> intent(N), object(N);
  for (int i = 0; i < N; ++i) intent[i] = i % 3, object[i] = i % 2;
  io::Npz z;
  z.set("rot6d", io::NpyArray::from_float32({N, T, 55, 6}, rot.data()));
  z.set("transl", io::NpyArray::from_float32({N, T, 3}, tr.data()));
  z.set("object_transl", io::NpyArray::from_float32({N, T, 3}, ot.data()));
  z.set("object_rot6d", io::NpyArray::from_float32({N, T, 6}, orot.data()));
  z.set("joints", io::NpyArray::from_float32({N, T, 55, 3}, j.data()));
  z.set("betas", io::NpyArray::from_float32({N, 10}, b.data()));
  z.set("intent_index", io::NpyArray::from_int64({N}, intent.data()));
  z.set("object_index", io::NpyArray::from_int64({N}, object.data()));
  z.set("intents", io::NpyArray::from_strings({3}, {"drink", "pass", "lift"}));
  z.set("objects", io::NpyArray::from_strings({2}, {"cup", "mug"}));
  z.save(path);
}

class TrainerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("imos_train_test_" + std::to_string(getpid()));
    fs::create_directories(dir_ / "data");
    write_windows((dir_ / "data/windows_train.npz").string(), 64, 1);
    write_windows((dir_ / "data/windows_val.npz").string(), 16, 2);
    body_path_ = (dir_ / "body.npz").string();
    testing_support::random_model_npz(200, 10, false, 5).save(body_path_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  TrainOptions options(const std::string& out) {
    TrainOptions o;
    o.data_dir = (dir_ / "data").string();
    o.out = (dir_ / out).string();
    o.body_path = body_path_;
    o.text = "onehot";
    o.epochs = 2;
    o.batch = 32;
    o.threads = 1;
    o.quiet = true;
    return o;
  }
  fs::path dir_;
  std::string body_path_;
};

TEST_F(TrainerTest, TrainsLogsAndResumes) {
  TrainOptions o = options("m.npz");
  const TrainReport r = train(o);
  EXPECT_EQ(r.epochs_run, 2);
  EXPECT_TRUE(std::isfinite(r.final_train_loss));
  EXPECT_GT(r.final_val_mpjpe_mm, 0);
  EXPECT_GT(r.samples_per_second, 0);
  ASSERT_TRUE(fs::exists(o.out));
  std::ifstream csv(r.log_path);
  int lines = 0;
  for (std::string l; std::getline(csv, l);) ++lines;
  EXPECT_EQ(lines, 3);  // header + 2 epochs
  // The loss curve beside the model: two panels, one polyline per series, 2 points each.
  std::ifstream svg(o.out + ".svg");
  const std::string text((std::istreambuf_iterator<char>(svg)), {});
  EXPECT_EQ(text.rfind("<svg", 0), 0u);
  int polylines = 0;
  for (size_t at = text.find("<polyline"); at != std::string::npos; at = text.find("<polyline", at + 1)) ++polylines;
  EXPECT_EQ(polylines, 3);  // train loss, val loss, val MPJPE
  o.epochs = 3;
  o.resume = true;
  const TrainReport r2 = train(o);
  EXPECT_EQ(r2.epochs_run, 1);
  const body::BodyModel bm = body::load_body_model(body_path_);
  const model::ImosModel m = model::load_model(o.out, bm);
  EXPECT_EQ(m->intents.size(), 3u);
}

TEST_F(TrainerTest, BadOptionsAndData) {
  TrainOptions o = options("bad.npz");
  o.batch = 33;
  o.micro_batches = 2;
  EXPECT_THROW(train(o), std::invalid_argument);
  o = options("bad.npz");
  o.data_dir = (dir_ / "nowhere").string();
  EXPECT_THROW(train(o), IoError);
  o = options("bad.npz");
  o.batch = 1000;  // more than the data
  EXPECT_THROW(train(o), IoError);
  EXPECT_FALSE(fs::exists(dir_ / "bad.npz"));
}

int run(const std::vector<std::string>& args) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

TEST_F(TrainerTest, DataParallelMatchesOneProcess) {
  const std::string imos = std::string(IMOS_BIN_DIR) + "/imos";
  ASSERT_TRUE(fs::exists(imos)) << imos;
  const std::string data = (dir_ / "data").string();
  const std::vector<std::string> common = {imos, "train", "--data", data, "--body", body_path_, "--text", "onehot", "--epochs", "2",
                                           "--batch", "32", "--threads", "1", "--quiet"};
  // One process, each batch as two halves (gradients averaged).
  auto one = common;
  one.insert(one.end(), {"--out", (dir_ / "one.npz").string(), "--micro-batches", "2"});
  int status = 0;
  waitpid(run(one), &status, 0);
  ASSERT_EQ(WEXITSTATUS(status), 0);
  // Two processes over ProcessGroupGloo with a TCP store on loopback.
  const std::string master = "127.0.0.1:" + std::to_string(29500 + getpid() % 2000);
  std::vector<pid_t> pids;
  for (int rank = 0; rank < 2; ++rank) {
    auto a = common;
    a.insert(a.end(), {"--out", (dir_ / ("dp" + std::to_string(rank) + ".npz")).string(), "--world-size", "2",
                       "--rank", std::to_string(rank), "--master", master});
    pids.push_back(run(a));
  }
  for (pid_t p : pids) {
    waitpid(p, &status, 0);
    ASSERT_EQ(WEXITSTATUS(status), 0);
  }
  const body::BodyModel bm = body::load_body_model(body_path_);
  model::ImosModel a = model::load_model((dir_ / "one.npz").string(), bm);
  model::ImosModel b = model::load_model((dir_ / "dp0.npz").string(), bm);
  auto pa = a->named_parameters(), pb = b->named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  double max_diff = 0;
  for (auto& kv : pa) max_diff = std::max(max_diff, (kv.value() - pb[kv.key()]).abs().max().item<double>());
  EXPECT_LT(max_diff, 1e-5) << "largest weight difference between 1 process and 2 processes";
  EXPECT_FALSE(fs::exists(dir_ / "dp1.npz"));  // only rank 0 writes the model
}

}  // namespace
}  // namespace imos::train
