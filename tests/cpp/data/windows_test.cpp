// Training windows (data/windows.h): IMoS's key-frame sampling over the contact interval, the
// window arrays and the stacked file.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "body/body_model.h"
#include "body/forward.h"
#include "data/choreographer.h"
#include "data/windows.h"
#include "io/npz.h"
#include "math/rotation.h"
#include "objects/catalog.h"

namespace imos::data {
namespace {

const body::BodyModel& default_body() {
  static const body::BodyModel m = body::load_body_model(body::default_body_path());
  return m;
}

// A synthetic sequence: contact over [first, last], smooth poses, a moving object.
Motion sequence(int F, int first, int last) {
  Motion m = Motion::zeros(F);
  m.fps = 120;
  m.intent = "drink";
  m.object_name = "cup";
  m.subject = "s2";
  m.gender = "male";
  for (int f = 0; f < F; ++f) {
    for (int j = 0; j < kNumJoints; ++j)
      for (int c = 0; c < 3; ++c) m.poses(f, 3 * j + c) = 0.3f * std::sin(0.01f * f + j + c);
    m.transl.row(f) << 0.01f * f, 0.05f, -0.002f * f;
    m.object_translation.row(f) << 0.1f, 0.8f + 0.001f * f, 0.4f;
    if (f >= first && f <= last) m.contact(f, 1) = 1;
  }
  m.betas(0) = 0.5f;
  return m;
}

TEST(KeyFrames, TwentyAtAStepOverTheContactInterval) {
  const KeyFrames k = select_key_frames(sequence(600, 100, 500));
  EXPECT_EQ(k.first, 100);
  EXPECT_EQ(k.last, 500);
  EXPECT_EQ(k.step, 20);  // floor(400 / 20)
  EXPECT_FALSE(k.step_guarded);
  ASSERT_EQ(k.frames.size(), 20u);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(k.frames[i], 100 + 20 * i);
  // Odd lengths floor the step; frames stay strictly below `last`.
  const KeyFrames o = select_key_frames(sequence(600, 10, 429));
  EXPECT_EQ(o.step, 20);
  EXPECT_LT(o.frames.back(), 429);
}

TEST(KeyFrames, ShortIntervalsAreGuardedAndYieldNoWindow) {
  const Motion m = sequence(200, 50, 62);
  const KeyFrames k = select_key_frames(m);
  EXPECT_TRUE(k.step_guarded);
  EXPECT_EQ(k.step, 1);
  EXPECT_EQ(k.frames.size(), 12u);  // 50..61
  const WindowResult w = make_window(m, default_body(), "short");
  EXPECT_FALSE(w.ok);
  EXPECT_NE(w.reason.find("fewer than 15"), std::string::npos) << w.reason;
  Motion none = sequence(200, 1, 0);
  EXPECT_EQ(select_key_frames(none).first, -1);
  EXPECT_EQ(make_window(none, default_body(), "none").reason, "no hand contact");
}

TEST(Windows, ArraysFollowTheSourceFramesWithTheOriginShift) {
  const Motion m = sequence(600, 100, 500);
  const WindowResult r = make_window(m, default_body(), "s2_cup_drink_1");
  ASSERT_TRUE(r.ok) << r.reason;
  const Window& w = r.window;
  ASSERT_EQ(w.frames.size(), static_cast<size_t>(kWindowFrames));
  EXPECT_EQ(w.frames.front(), 100);
  EXPECT_EQ(w.frames.back(), 100 + 14 * 20);
  EXPECT_FLOAT_EQ(w.fps, 6.0f);  // 120 / 20
  EXPECT_EQ(w.intent_index, objects::intent_index("drink"));
  EXPECT_EQ(objects::object_catalog()[w.object_index].name, "cup");
  EXPECT_EQ(imos_object_list()[w.object_index_imos], "cup");
  EXPECT_EQ(w.subject, "s2");
  // Origin: the first kept frame's translation, on x, y and z.
  EXPECT_TRUE(w.origin.isApprox(m.transl.row(100).transpose()));
  EXPECT_TRUE(w.transl.row(0).isZero(1e-7));
  for (int i = 0; i < kWindowFrames; ++i) {
    const int f = w.frames[i];
    EXPECT_TRUE((w.transl.row(i) + w.origin.transpose()).isApprox(m.transl.row(f), 1e-6));
    EXPECT_TRUE((w.object_transl.row(i) + w.origin.transpose()).isApprox(m.object_translation.row(f), 1e-6));
    EXPECT_EQ(w.contact(i, 1), 1.f);
    // 6D = the first two rows of each joint's rotation matrix.
    for (int j : {0, 18, 40}) {
      const Eigen::Vector3f a = m.poses.row(f).segment<3>(3 * j).transpose();
      const Eigen::Matrix3f R = math::matrix_from_axis_angle<float>(a);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(w.rot6d(i, 6 * j + c), R(0, c), 1e-5);
        EXPECT_NEAR(w.rot6d(i, 6 * j + 3 + c), R(1, c), 1e-5);
      }
    }
  }
  // Joints: body forward of the same frames (betas of the sequence), shifted.
  RowMatrixXf poses(kWindowFrames, 165);
  RowMatrixX3f tr(kWindowFrames, 3);
  for (int i = 0; i < kWindowFrames; ++i) poses.row(i) = m.poses.row(w.frames[i]), tr.row(i) = w.transl.row(i);
  body::ForwardOptions fo;
  fo.compute_vertices = false;
  const RowMatrixXf J = body::forward(default_body(), poses, tr, m.betas, fo).joints;
  EXPECT_TRUE(J.isApprox(w.joints, 1e-6));
}

TEST(Windows, StackedFileHasTheDocumentedKeysAndShapes) {
  std::vector<Window> ws;
  for (int k = 0; k < 3; ++k) {
    const WindowResult r = make_window(sequence(500 + 40 * k, 50, 450 + 30 * k), default_body(), "seq" + std::to_string(k));
    ASSERT_TRUE(r.ok);
    ws.push_back(r.window);
  }
  const std::string path = (std::filesystem::temp_directory_path() / "imos_windows_test.npz").string();
  save_windows(ws, path);
  const io::Npz z = io::Npz::load(path);
  const int64_t N = 3, T = kWindowFrames;
  const std::vector<std::pair<std::string, std::vector<int64_t>>> shapes = {
      {"rot6d", {N, T, 55, 6}}, {"transl", {N, T, 3}}, {"object_transl", {N, T, 3}}, {"object_rot6d", {N, T, 6}},
      {"contact", {N, T, 2}},   {"joints", {N, T, 55, 3}}, {"betas", {N, 10}},      {"origin", {N, 3}},
      {"fps", {N}},             {"intent_index", {N}},   {"object_index", {N}},    {"object_index_imos", {N}},
      {"frames", {N, T}},       {"subject", {N}},        {"gender", {N}},          {"sequence", {N}},
      {"intent", {N}},          {"object", {N}}};
  for (const auto& [key, shape] : shapes) {
    ASSERT_TRUE(z.has(key)) << key;
    EXPECT_EQ(z.at(key).shape, shape) << key;
  }
  EXPECT_EQ(z.at("rot6d").dtype, io::DType::kFloat32);
  EXPECT_EQ(z.at("intent_index").dtype, io::DType::kInt64);
  EXPECT_EQ(z.at("intents").shape, std::vector<int64_t>{29});
  EXPECT_EQ(z.at("sequence").strings[2], "seq2");
  // An empty split still writes N = 0 arrays.
  save_windows({}, path);
  EXPECT_EQ(io::Npz::load(path).at("rot6d").shape, (std::vector<int64_t>{0, T, 55, 6}));
  std::filesystem::remove(path);
}

// ---- the window of a choreographer take, solved only as far as its rows need ----------------

struct TakeCase {
  const char* subject;
  const char* object;
  const char* intent;
  int take;
  float betas0;  // 0: zero betas, else a shape scaled from it (synthesis seeds with the user's)
};

class TakeWindows : public ::testing::TestWithParam<TakeCase> {
 protected:
  // Synthesis's initial-state choreographer: 30 fps.
  static const Choreographer& choreographer() {
    static const Choreographer c(default_body(), [] {
      ChoreographerOptions o;
      o.fps = 30;
      return o;
    }());
    return c;
  }
  static TakeSpec spec_of(const TakeCase& c) {
    TakeSpec s;
    s.subject = c.subject, s.object = c.object, s.intent = c.intent, s.take = c.take;
    s.betas = Eigen::VectorXf::Zero(kNumBetas);
    for (int i = 0; i < kNumBetas; ++i) s.betas(i) = c.betas0 * std::cos(1.7f * i);
    return s;
  }
};

TEST_P(TakeWindows, FirstRowsEqualTheWindowOfTheWholeTake) {
  const Choreographer& ch = choreographer();
  const TakeSpec spec = spec_of(GetParam());
  const WindowResult full = make_window(ch.make(spec), default_body(), sequence_name(spec));
  ASSERT_TRUE(full.ok) << full.reason;
  for (int rows : {kPastFrames, kWindowFrames}) {
    const WindowResult head = make_window(ch, spec, rows);
    ASSERT_TRUE(head.ok) << head.reason;
    const Window &a = head.window, &b = full.window;
    EXPECT_EQ(a.sequence, b.sequence);
    EXPECT_EQ(a.subject, b.subject);
    EXPECT_EQ(a.gender, b.gender);
    EXPECT_EQ(a.intent_index, b.intent_index);
    EXPECT_EQ(a.object_index, b.object_index);
    EXPECT_EQ(a.object_index_imos, b.object_index_imos);
    EXPECT_EQ(a.frames, std::vector<int>(b.frames.begin(), b.frames.begin() + rows));
    EXPECT_EQ(a.fps, b.fps);
    EXPECT_EQ(a.origin, b.origin);
    EXPECT_EQ(a.betas, b.betas);
    // Bit for bit, not just to float precision: the same frames solved by the same code.
    EXPECT_EQ(a.rot6d, b.rot6d.topRows(rows));
    EXPECT_EQ(a.transl, b.transl.topRows(rows));
    EXPECT_EQ(a.object_transl, b.object_transl.topRows(rows));
    EXPECT_EQ(a.object_rot6d, b.object_rot6d.topRows(rows));
    EXPECT_EQ(a.contact, b.contact.topRows(rows));
    EXPECT_EQ(a.joints, b.joints.topRows(rows));
  }
}

// Right- and left-handed subjects (s4 and s8 mostly use the left hand), one hand, both hands
// (camera, binoculars), a hand-over (offhand), later takes and non-zero shapes.
INSTANTIATE_TEST_SUITE_P(Synthesis, TakeWindows,
                         ::testing::Values(TakeCase{"s2", "cup", "drink", 1, 0}, TakeCase{"s4", "camera", "takepicture", 1, 0},
                                           TakeCase{"s8", "mug", "pass", 2, 0.8f}, TakeCase{"s5", "phone", "call", 1, 0},
                                           TakeCase{"s4", "apple", "eat", 3, -0.6f}, TakeCase{"s3", "camera", "offhand", 1, 0},
                                           TakeCase{"s8", "binoculars", "lift", 1, 0.5f}, TakeCase{"s9", "mug", "lift", 2, 0}),
                         [](const auto& info) {
                           return std::string(info.param.subject) + "_" + info.param.object + "_" + info.param.intent + "_" +
                                  std::to_string(info.param.take) + (info.param.betas0 != 0 ? "_betas" : "");
                         });

}  // namespace
}  // namespace imos::data
