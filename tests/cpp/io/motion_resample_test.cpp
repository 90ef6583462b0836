// Tests of resample_motion: frame counts, endpoints kept, slerp (not per-component lerp) between
// frames, linear translations, retiming, bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "io/motion_resample.h"
#include "math/rotation.h"

namespace imos {
namespace {

// A 3-frame motion at 10 fps: joint 5 turns about y by 0, 90 and 180 degrees.
Motion turning() {
  Motion m = Motion::zeros(3);
  m.fps = 10;
  for (int f = 0; f < 3; ++f) {
    m.poses(f, 3 * 5 + 1) = static_cast<float>(f * M_PI / 2 * 0.999);
    m.transl.row(f) << 0.1f * f, 1.0f, -0.2f * f;
    m.object_translation.row(f) << 0.f, 0.5f * f, 0.f;
  }
  m.contact.setZero();
  m.contact(2, 1) = 1;
  m.intent = "drink";
  m.seed = 9;
  return m;
}

TEST(MotionResample, FrameCountAndEndpoints) {
  const Motion m = turning();
  const Motion r = resample_motion(m, 30);
  EXPECT_EQ(r.num_frames(), 7);  // 0.2 s at 30 fps
  EXPECT_FLOAT_EQ(r.fps, 30.f);
  EXPECT_LT((r.poses.row(0) - m.poses.row(0)).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((r.poses.row(6) - m.poses.row(2)).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((r.transl.row(6) - m.transl.row(2)).norm(), 1e-6);
  EXPECT_EQ(r.intent, "drink");
  EXPECT_EQ(r.seed, 9);
}

TEST(MotionResample, SlerpsRotationsAndLerpsTranslations) {
  const Motion r = resample_motion(turning(), 40);  // 9 frames; frame 2 is source frame 0.5
  ASSERT_EQ(r.num_frames(), 9);
  // Half-way between 0 and ~90 degrees about y: ~45 degrees about y, unit speed in angle.
  EXPECT_NEAR(r.poses(2, 3 * 5 + 1), M_PI / 4 * 0.999, 1e-5);
  EXPECT_NEAR(r.poses(1, 3 * 5 + 1), M_PI / 8 * 0.999, 1e-5);
  EXPECT_NEAR(r.transl(2, 0), 0.05f, 1e-6);
  EXPECT_NEAR(r.object_translation(6, 1), 0.75f, 1e-6);
  EXPECT_EQ(r.contact(8, 1), 1);
  EXPECT_EQ(r.contact(0, 1), 0);
}

TEST(MotionResample, RetimesToSeconds) {
  const Motion r = resample_motion(turning(), 30, 1.0);
  EXPECT_EQ(r.num_frames(), 31);
  EXPECT_NEAR(r.poses(15, 3 * 5 + 1), M_PI / 2 * 0.999, 1e-5);  // the middle source frame at 0.5 s
}

TEST(MotionResample, RejectsBadRates) {
  EXPECT_THROW(resample_motion(turning(), 0), std::invalid_argument);
  EXPECT_THROW(resample_motion(turning(), std::nan("")), std::invalid_argument);
  EXPECT_THROW(resample_motion(Motion::zeros(1), 30), std::invalid_argument);
}

}  // namespace
}  // namespace imos
