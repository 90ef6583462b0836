// Tests of core/synth on the default body with an untrained checkpoint the test writes (random
// weights, the full vocabulary): the mechanics a user relies on, independent of what the shipped
// model learned: shapes and labels, determinism per seed, samples = consecutive seeds, the
// initial state at the first frame, the object rigidly in the hand, retiming, bad input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "body/body_model.h"
#include "body/forward.h"
#include "data/choreographer.h"
#include "data/windows.h"
#include "io/io_error.h"
#include "math/rotation.h"
#include "model/imos_model.h"
#include "objects/catalog.h"
#include "synth/synthesize.h"
#include "train/intent_table.h"

namespace imos::synth {
namespace {

namespace fs = std::filesystem;

class SynthTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fs::temp_directory_path() / ("imos_synth_test_" + std::to_string(getpid())));
    fs::create_directories(*dir_);
    const body::BodyModel bm = body::load_body_model(body::default_body_path());
    std::vector<std::string> objs;
    for (const auto& o : objects::object_catalog()) objs.push_back(o.name);
    torch::manual_seed(7);
    model::ImosModel m(model::ModelConfig::from_preset("compact"), bm, objects::intent_list(),
                       train::intent_table("onehot", objects::intent_list()), objs);
    m->eval();
    model::save_model(m, model_path());
    synth_ = new Synthesizer(model_path());
  }
  static void TearDownTestSuite() {
    delete synth_;
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string model_path() { return (*dir_ / "untrained.npz").string(); }
  static SynthRequest request(const std::string& intent = "drink", const std::string& object = "cup") {
    SynthRequest r;
    r.intent = intent;
    r.object = object;
    return r;
  }
  static fs::path* dir_;
  static Synthesizer* synth_;
};
fs::path* SynthTest::dir_ = nullptr;
Synthesizer* SynthTest::synth_ = nullptr;

TEST_F(SynthTest, ShapesLabelsAndFrameRate) {
  SynthRequest r = request();
  r.seed = 3;
  r.fps = 24;
  const std::vector<Motion> ms = synth_->run(r);
  ASSERT_EQ(ms.size(), 1u);
  const Motion& m = ms[0];
  EXPECT_NO_THROW(m.validate());
  EXPECT_EQ(m.intent, "drink");
  EXPECT_EQ(m.object_name, "cup");
  EXPECT_EQ(m.seed, 3);
  EXPECT_FLOAT_EQ(m.fps, 24.f);
  EXPECT_GT(m.num_frames(), 24);  // the 15 key frames span more than a second
  EXPECT_EQ(m.betas, Eigen::VectorXf::Zero(kNumBetas));
  // Held throughout by at least one hand.
  for (int f = 0; f < m.num_frames(); ++f) EXPECT_TRUE(m.contact(f, 0) || m.contact(f, 1)) << f;
}

TEST_F(SynthTest, DeterministicPerSeedAndSamplesAreConsecutiveSeeds) {
  SynthRequest r = request("pass", "mug");
  r.seed = 11;
  const Motion a = synth_->run(r)[0], b = synth_->run(r)[0];
  EXPECT_EQ(a.poses, b.poses);
  EXPECT_EQ(a.transl, b.transl);
  r.seed = 12;
  const Motion c = synth_->run(r)[0];
  ASSERT_EQ(c.poses.rows(), c.poses.rows());
  EXPECT_TRUE(a.poses.rows() != c.poses.rows() || (a.poses - c.poses).cwiseAbs().maxCoeff() > 1e-3);
  r.seed = 11;
  r.samples = 3;
  const std::vector<Motion> ms = synth_->run(r);
  ASSERT_EQ(ms.size(), 3u);
  for (int k = 0; k < 3; ++k) {
    SynthRequest one = request("pass", "mug");
    one.seed = 11 + k;
    const Motion s = synth_->run(one)[0];
    EXPECT_EQ(ms[k].seed, 11 + k);
    ASSERT_EQ(ms[k].num_frames(), s.num_frames());
    EXPECT_LT((ms[k].poses - s.poses).cwiseAbs().maxCoeff(), 1e-4) << k;  // batched = alone
  }
}

TEST_F(SynthTest, StartsFromTheChoreographersGraspedState) {
  SynthRequest r = request();
  r.seed = 5;
  r.fps = 30;
  const Motion m = synth_->run(r)[0];
  // The same initial take, built the way the synthesizer documents it (seed 5: subject s7, take 1).
  const body::BodyModel bm = body::load_body_model(body::default_body_path());
  data::ChoreographerOptions co;
  co.fps = 30;
  const data::Choreographer ch(bm, co);
  data::TakeSpec spec;
  spec.subject = "s7";
  spec.object = "cup";
  spec.intent = "drink";
  spec.take = 1;
  spec.betas = Eigen::VectorXf::Zero(kNumBetas);
  const Motion take = ch.make(spec);
  const data::WindowResult w = data::make_window(take, bm, "x");
  ASSERT_TRUE(w.ok) << w.reason;
  const int f0 = w.window.frames[0];
  EXPECT_LT((m.poses.row(0) - take.poses.row(f0)).cwiseAbs().maxCoeff(), 1e-4);
  EXPECT_LT((m.transl.row(0) - take.transl.row(f0)).norm(), 1e-5);
  EXPECT_LT((m.object_translation.row(0) - take.object_translation.row(f0)).norm(), 2e-3);
}

TEST_F(SynthTest, ObjectMovesRigidlyWithTheHoldingWrist) {
  SynthRequest r = request("lift", "hammer");
  r.seed = 2;
  const Motion m = synth_->run(r)[0];
  const body::BodyModel bm = body::load_body_model(body::default_body_path());
  body::ForwardOptions fo;
  fo.compute_vertices = false;
  const RowMatrixXf J = body::forward(bm, m.poses, m.transl, m.betas, fo).joints;
  const int wrist = m.contact(0, 1) ? 21 : 20;
  // Distance from the wrist to the object origin: constant while held.
  const auto dist = [&](int f) { return (J.block<1, 3>(f, 3 * wrist) - m.object_translation.row(f)).norm(); };
  const float d0 = dist(0);
  float worst = 0;
  for (int f = 1; f < m.num_frames(); ++f) worst = std::max(worst, std::abs(dist(f) - d0));
  EXPECT_LT(worst, 1e-3f);
}

TEST_F(SynthTest, SecondsRetimesTheMotion) {
  SynthRequest r = request();
  r.seconds = 2.0;
  r.fps = 30;
  const Motion m = synth_->run(r)[0];
  EXPECT_EQ(m.num_frames(), 61);
}

TEST_F(SynthTest, BadRequestsSayWhatIsWrong) {
  const auto message = [&](SynthRequest r) {
    try {
      synth_->run(r);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  EXPECT_NE(message(request("dance", "cup")).find("dance"), std::string::npos);
  EXPECT_NE(message(request("drink", "saxophone")).find("saxophone"), std::string::npos);
  const std::string unsupported = message(request("takepicture", "cup"));
  EXPECT_NE(unsupported.find("does not support"), std::string::npos) << unsupported;
  SynthRequest b = request();
  b.betas = Eigen::VectorXf::Zero(3);
  EXPECT_NE(message(b).find("betas"), std::string::npos);
  SynthRequest s = request();
  s.samples = 0;
  EXPECT_NE(message(s).find("samples"), std::string::npos);
}

TEST_F(SynthTest, MissingOrCorruptModelIsAnIoErrorNamingTheFile) {
  const std::string missing = (*dir_ / "nope.npz").string();
  try {
    Synthesizer s(missing);
    FAIL() << "no error";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos);
  }
  const std::string corrupt = (*dir_ / "corrupt.npz").string();
  {
    std::ifstream in(model_path(), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(corrupt, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  EXPECT_THROW(Synthesizer s(corrupt), IoError);
}

}  // namespace
}  // namespace imos::synth
