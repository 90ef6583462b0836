// The procedural choreographer (data/choreographer.h), its IK helpers (data/ik.h) and the
// physical consistency checks (data/consistency.h), on the default body.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "body/body_model.h"
#include "body/forward.h"
#include "data/choreographer.h"
#include "data/consistency.h"
#include "data/ik.h"
#include "data/program.h"
#include "math/rotation.h"
#include "objects/catalog.h"

namespace imos::data {
namespace {

const body::BodyModel& default_body() {
  static const body::BodyModel m = body::load_body_model(body::default_body_path());
  return m;
}

const Choreographer& choreographer() {
  static const Choreographer c(default_body());
  return c;
}

Mat3 random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> N(0, 1);
  return Quat(N(rng), N(rng), N(rng), N(rng)).normalized().toRotationMatrix();
}

// ---- ik.h --------------------------------------------------------------------------------

TEST(Ik, TwoBoneReachesAndKeepsBoneLengths) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < 200; ++i) {
    const Vec3 root(U(rng), U(rng), U(rng)), dir = Vec3(U(rng), U(rng), U(rng)).normalized();
    const double l1 = 0.3, l2 = 0.25, d = 0.1 + 0.44 * (0.5 + 0.5 * U(rng));
    const TwoBoneResult r = two_bone_ik(root, l1, l2, root + d * dir, -Vec3::UnitY(), U(rng) * 3);
    EXPECT_TRUE(r.reached);
    EXPECT_NEAR((r.mid - root).norm(), l1, 1e-9);
    EXPECT_NEAR((r.end - r.mid).norm(), l2, 1e-9);
    EXPECT_NEAR((r.end - (root + d * dir)).norm(), 0, 1e-9);
  }
  // Out of reach: straightened toward the target, flagged.
  const TwoBoneResult far = two_bone_ik(Vec3::Zero(), 0.3, 0.25, Vec3(1, 0, 0), -Vec3::UnitY(), 0);
  EXPECT_FALSE(far.reached);
  EXPECT_NEAR(far.end.x(), 0.55, 1e-3);
}

TEST(Ik, SwivelTurnsTheElbowAboutTheAxis) {
  const Vec3 root = Vec3::Zero(), target(0, 0, 0.4);
  const TwoBoneResult a = two_bone_ik(root, 0.3, 0.25, target, -Vec3::UnitY(), 0);
  const TwoBoneResult b = two_bone_ik(root, 0.3, 0.25, target, -Vec3::UnitY(), M_PI / 2);
  EXPECT_LT(a.mid.y(), -0.1);                      // swivel 0: elbow toward the pole (down)
  EXPECT_NEAR(b.mid.y(), 0, 1e-9);                 // a quarter turn about +z: toward +x
  EXPECT_GT(b.mid.x(), 0.1);
  EXPECT_NEAR(a.mid.z(), b.mid.z(), 1e-9);
}

TEST(Ik, SolveLimbReproducesThePositionsThroughForwardKinematics) {
  const RowMatrixX3f& J = choreographer().rig("s3").rest;
  const BodyRig& rig = choreographer().rig("s3");
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int i = 0; i < 50; ++i) {
    const HandRig& h = rig.hands[i % 2];
    JointRotations L = identity_rotations();
    L[9] = random_rotation(rng);
    JointFrame f = forward_joints(J, rig.parents, L, Vec3::Zero());
    const Vec3 s = f.p[h.shoulder];
    const Vec3 target = s + (0.2 + 0.3 * (0.5 + 0.5 * U(rng))) * Vec3(U(rng), U(rng), U(rng)).normalized();
    const TwoBoneResult ik = two_bone_ik(s, h.arm.l1, h.arm.l2, target, -Vec3::UnitY(), U(rng));
    const LimbRotations lr = solve_limb(h.arm, f.R[h.collar], s, ik.mid, ik.end, Vec3::UnitY());
    L[h.shoulder] = lr.root;
    L[h.elbow] = lr.mid;
    f = forward_joints(J, rig.parents, L, Vec3::Zero());
    EXPECT_NEAR((f.p[h.elbow] - ik.mid).norm(), 0, 1e-6);
    EXPECT_NEAR((f.p[h.wrist] - ik.end).norm(), 0, 1e-6);
    // The elbow is a hinge about its rest axis (up to the small residual that closes a rest
    // arm bent a little off the hinge plane).
    EXPECT_NEAR((lr.mid * h.arm.hinge - h.arm.hinge).norm(), 0, 1e-3);
  }
}

TEST(Ik, SwingTwistAndFrames) {
  std::mt19937 rng(3);
  for (int i = 0; i < 100; ++i) {
    const Quat q(random_rotation(rng));
    const Vec3 axis = Vec3(0.3, -0.5, 0.8).normalized();
    Quat s, t;
    swing_twist(q, axis, &s, &t);
    EXPECT_NEAR((s * t).angularDistance(q), 0, 1e-9);
    EXPECT_NEAR(t.vec().normalized().cross(axis).norm() * (t.vec().norm() > 1e-6), 0, 1e-6);
    EXPECT_NEAR(s.vec().dot(axis), 0, 1e-9);  // the swing's axis is perpendicular
    const Vec3 a0 = Vec3::Random().normalized(), b0 = Vec3::Random(), a1 = Vec3::Random().normalized(), b1 = Vec3::Random();
    const Mat3 R = align_frames(a0, b0, a1, b1);
    EXPECT_NEAR((R * a0 - a1).norm(), 0, 1e-9);
    EXPECT_NEAR((R.transpose() * R - Mat3::Identity()).norm(), 0, 1e-9);
  }
}

// ---- consistency.h: limits ------------------------------------------------------------------

TEST(JointLimits, RestIsInsideAndTheTableIsMirrored) {
  const auto& t = joint_limits();
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(joint_limit_excess(j, Mat3::Identity()), 0) << body::kJointNames[j];
    for (int k = 0; k < 3; ++k) EXPECT_LE(t[j].lo(k), t[j].hi(k));
  }
  // Left/right pairs: x kept, y and z mirrored.
  for (auto [l, r] : {std::pair{1, 2}, {4, 5}, {16, 17}, {18, 19}, {20, 21}, {25, 40}, {37, 52}}) {
    EXPECT_FLOAT_EQ(t[l].lo.x(), t[r].lo.x());
    EXPECT_FLOAT_EQ(t[l].lo.y(), -t[r].hi.y());
    EXPECT_FLOAT_EQ(t[l].hi.z(), -t[r].lo.z());
  }
  // A knee bent forward (flexion +x, 90 deg) is fine; bent backward 30 deg is not.
  EXPECT_EQ(joint_limit_excess(4, axis_rotation(Vec3::UnitX(), M_PI / 2)), 0);
  EXPECT_NEAR(joint_limit_excess(4, axis_rotation(Vec3::UnitX(), -0.6)), 0.5, 1e-6);
  // Components read pure rotations as their angle.
  const Vec3 c = limit_components(18, axis_rotation(Vec3::UnitX(), -1.0));
  EXPECT_NEAR(c.x(), -1.0, 1e-9);
  EXPECT_NEAR(c.tail<2>().norm(), 0, 1e-9);
}

// ---- subjects -----------------------------------------------------------------------------

TEST(Subjects, GrabGendersSplitAndFixedShapes) {
  ASSERT_EQ(subject_ids().size(), 10u);
  for (const char* s : {"s1", "s2", "s8", "s9", "s10"}) EXPECT_EQ(subject_profile(s).gender, "male") << s;
  for (const char* s : {"s3", "s4", "s5", "s6", "s7"}) EXPECT_EQ(subject_profile(s).gender, "female") << s;
  EXPECT_EQ(split_of("s1"), "val");
  EXPECT_EQ(split_of("s10"), "test");
  for (int i = 2; i <= 9; ++i) EXPECT_EQ(split_of("s" + std::to_string(i)), "train");
  EXPECT_EQ(subject_profile("s4").betas, subject_profile("s4").betas);
  EXPECT_NE(subject_profile("s4").betas, subject_profile("s5").betas);
  EXPECT_THROW(subject_profile("s11"), std::invalid_argument);
  EXPECT_EQ(sequence_name({"s2", "cup", "drink", 3, 0}), "s2_cup_drink_3");
  EXPECT_NE(take_seed({"s2", "cup", "drink", 1, 0}), take_seed({"s2", "cup", "drink", 1, 1}));
}

TEST(Programs, EveryCatalogPairHasAProgramStartingAtRest) {
  std::mt19937_64 rng(5);
  for (const auto& o : objects::object_catalog()) {
    for (const auto& intent : o.intents) {
      Style st;
      st.rng = &rng;
      const Program p = make_program(intent, o, st);
      ASSERT_GE(p.keys.size(), 2u) << o.name << " " << intent;
      EXPECT_EQ(p.keys.front().anchor, Anchor::kRest);
      EXPECT_EQ(p.keys.front().t, 0);
      for (size_t i = 1; i < p.keys.size(); ++i) EXPECT_GE(p.keys[i].t, p.keys[i - 1].t) << o.name << " " << intent;
      EXPECT_NEAR(p.duration, p.keys.back().t, 1e-9);
      EXPECT_GT(p.duration, 1.0);
      EXPECT_LT(p.duration, 12.0);
      if (p.put_back) EXPECT_EQ(p.keys.back().anchor, Anchor::kRest) << o.name << " " << intent;
    }
  }
}

// ---- whole takes ------------------------------------------------------------------------------

struct Case {
  const char* subject;
  const char* object;
  const char* intent;
};

class Takes : public ::testing::TestWithParam<Case> {};

TEST_P(Takes, PassTheConsistencyChecksAndFollowGrabsProtocol) {
  const Case c = GetParam();
  const Choreographer& ch = choreographer();
  TakeInfo info;
  const Motion m = ch.make({c.subject, c.object, c.intent, 1, 0}, &info);
  ASSERT_NO_THROW(m.validate());
  EXPECT_EQ(m.fps, 120.f);
  EXPECT_EQ(m.subject, c.subject);
  EXPECT_EQ(m.gender, subject_profile(c.subject).gender);
  EXPECT_EQ(m.intent, c.intent);
  EXPECT_EQ(m.object_name, c.object);
  const auto geo = ch.object(c.object);
  const ConsistencyChecker checker(default_body(), m.betas);
  const ConsistencyReport r = checker.check(m, geo->mesh, *geo->query);
  for (const auto& f : r.failures) ADD_FAILURE() << c.subject << "_" << c.object << "_" << c.intent << ": " << f;
  EXPECT_LE(r.drift_m, 0.001);
  EXPECT_LE(r.penetration_m, 0.005);
  // GRAB's protocol: at rest at the start and the end, the object on the table at both ends,
  // held in between.
  const int F = m.num_frames();
  EXPECT_FALSE(m.contact(0, 0) || m.contact(0, 1));
  EXPECT_FALSE(m.contact(F - 1, 0) || m.contact(F - 1, 1));
  int held = 0;
  for (int f = 0; f < F; ++f) held += m.contact(f, 0) || m.contact(f, 1);
  EXPECT_GT(held, 120);  // at least a second in the hand
  EXPECT_NEAR(m.object_translation(0, 1), ch.options().table_height, 1e-5);
  if (std::string(c.intent) != "pass") EXPECT_NEAR(m.object_translation(F - 1, 1), ch.options().table_height, 0.003);
  // Starts from the relaxed A-pose: hands below the hips, not the T-pose.
  const body::BodyOutput out = body::forward(default_body(), m.poses.topRows(1), m.transl.topRows(1), m.betas, {false});
  EXPECT_LT(out.joints(0, 3 * 20 + 1), out.joints(0, 3 * 0 + 1) + 0.05);
  EXPECT_LT(out.joints(0, 3 * 21 + 1), out.joints(0, 3 * 0 + 1) + 0.05);
}

INSTANTIATE_TEST_SUITE_P(Default, Takes,
                         ::testing::Values(Case{"s2", "cup", "drink"}, Case{"s4", "cup", "pour"},
                                           Case{"s1", "cubemedium", "pass"}, Case{"s10", "spheremedium", "lift"},
                                           Case{"s3", "cylindermedium", "offhand"}, Case{"s4", "apple", "eat"},
                                           Case{"s8", "phone", "call"}),
                         [](const auto& info) {
                           return std::string(info.param.subject) + "_" + info.param.object + "_" + info.param.intent;
                         });

TEST(Takes, DrinkBringsTheCupToTheMouth) {
  const Choreographer& ch = choreographer();
  const Motion m = ch.make({"s5", "cup", "drink", 1, 0});
  const body::BodyOutput out = body::forward(default_body(), m.poses, m.transl, m.betas, {false});
  const BodyRig& rig = ch.rig("s5");
  // Closest approach of the cup's rim to the mouth landmark.
  double best = 1e9;
  for (int f = 0; f < m.num_frames(); ++f) {
    JointRotations L;
    for (int j = 0; j < kNumJoints; ++j)
      L[j] = math::matrix_from_axis_angle<double>(Vec3(m.poses.row(f).segment<3>(3 * j).transpose().cast<double>()));
    const JointFrame jf = forward_joints(rig.rest, rig.parents, L, m.transl.row(f).transpose().cast<double>());
    const Vec3 mouth = landmark(jf, rig.head.mouth);
    Mat3 R;
    for (int k = 0; k < 9; ++k) R(k / 3, k % 3) = m.object_rotation(f, k);
    const Vec3 t = m.object_translation.row(f).transpose().cast<double>();
    const Vec3 top = R * Vec3(0, objects::find_object("cup").size.y(), 0) + t;
    best = std::min(best, (top - mouth).norm());
  }
  EXPECT_LT(best, 0.08);
}

TEST(Takes, DeterministicFromTheSeed) {
  const Choreographer& ch = choreographer();
  const Motion a = ch.make({"s6", "cubemedium", "pass", 1, 42});
  const Motion b = ch.make({"s6", "cubemedium", "pass", 1, 42});
  const Motion c = ch.make({"s6", "cubemedium", "pass", 1, 43});
  ASSERT_EQ(a.num_frames(), b.num_frames());
  EXPECT_EQ(a.poses, b.poses);
  EXPECT_EQ(a.object_translation, b.object_translation);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_TRUE(a.num_frames() != c.num_frames() || a.poses != c.poses);
}

TEST(Takes, TheStartOfATakeHasTheWholeTakesValues) {
  const Choreographer& ch = choreographer();
  // One hand (left-handed s8), both hands, and a hand-over whose second hand plans mid-take.
  for (const TakeSpec& spec : {TakeSpec{"s8", "phone", "call", 1, 0}, TakeSpec{"s2", "binoculars", "see", 1, 0},
                               TakeSpec{"s4", "camera", "offhand", 1, 0}}) {
    const Motion whole = ch.make(spec);
    const int n = whole.num_frames() * 2 / 3;
    ContactTrack planned;
    const Motion start = ch.make(spec, [&](const ContactTrack& c) {
      planned = c;
      return n;
    });
    EXPECT_EQ(planned, whole.contact) << sequence_name(spec);  // the timeline's contact is the solved one
    ASSERT_EQ(start.num_frames(), n);
    EXPECT_EQ(start.poses, whole.poses.topRows(n)) << sequence_name(spec);
    EXPECT_EQ(start.transl, whole.transl.topRows(n));
    EXPECT_EQ(start.object_rotation, whole.object_rotation.topRows(n));
    EXPECT_EQ(start.object_translation, whole.object_translation.topRows(n));
    EXPECT_EQ(start.contact, whole.contact.topRows(n));
    EXPECT_EQ(start.betas, whole.betas);
    EXPECT_EQ(start.seed, whole.seed);
    EXPECT_EQ(start.fps, whole.fps);
  }
  // More frames than the take has: the whole take.
  const TakeSpec spec{"s2", "cup", "drink", 1, 0};
  EXPECT_EQ(ch.make(spec, [](const ContactTrack& c) { return static_cast<int>(c.rows()) + 100; }).poses, ch.make(spec).poses);
}

TEST(Takes, UnknownNamesThrow) {
  EXPECT_THROW(choreographer().make({"s2", "cup", "juggle", 1, 0}), std::invalid_argument);
  EXPECT_THROW(choreographer().make({"s2", "anvil", "drink", 1, 0}), std::invalid_argument);
  EXPECT_THROW(choreographer().make({"s0", "cup", "drink", 1, 0}), std::invalid_argument);
}

// ---- consistency.h: each check catches its defect ------------------------------------------------

class Checks : public ::testing::Test {
 protected:
  void SetUp() override {
    m_ = choreographer().make({"s7", "cubemedium", "pass", 1, 0});
    geo_ = choreographer().object("cubemedium");
    checker_ = std::make_unique<ConsistencyChecker>(default_body(), m_.betas);
  }
  ConsistencyReport check(const Motion& m) const { return checker_->check(m, geo_->mesh, *geo_->query); }
  bool mentions(const ConsistencyReport& r, const std::string& what) const {
    for (const auto& f : r.failures)
      if (f.find(what) != std::string::npos) return true;
    return false;
  }
  Motion m_;
  std::shared_ptr<const ObjectGeometry> geo_;
  std::unique_ptr<ConsistencyChecker> checker_;
};

TEST_F(Checks, CleanTakePasses) { EXPECT_TRUE(check(m_).passed()); }

TEST_F(Checks, ObjectMovingWithoutAHandIsCaught) {
  Motion m = m_;
  m.object_translation(5, 0) += 0.05f;
  EXPECT_TRUE(mentions(check(m), "without a holding hand"));
}

TEST_F(Checks, DriftInTheHandIsCaught) {
  Motion m = m_;
  int f = 0;
  while (!m.contact(f, 0) && !m.contact(f, 1)) ++f;
  for (int k = 0; k < 60; ++k) m.object_translation(f + 30 + k, 2) += 0.004f;
  const ConsistencyReport r = check(m);
  EXPECT_TRUE(mentions(r, "drift"));
  EXPECT_NEAR(r.drift_m, 0.004, 1e-4);
}

TEST_F(Checks, HandInsideTheObjectIsCaught) {
  Motion m = m_;
  // Move the resting object onto the right hand at the first frame.
  const body::BodyOutput out = body::forward(default_body(), m.poses.topRows(1), m.transl.topRows(1), m.betas, {false});
  m.object_translation.row(0) = out.joints.row(0).segment<3>(3 * 21) - Eigen::RowVector3f(0, 0.04f, 0);
  const ConsistencyReport r = check(m);
  EXPECT_TRUE(mentions(r, "penetration"));
  EXPECT_GT(r.penetration_m, 0.005);
}

TEST_F(Checks, SkatingFloorAndLimitsAreCaught) {
  Motion skate = m_;
  for (int f = 100; f < skate.num_frames(); ++f) skate.transl(f, 0) += 0.03f;  // the whole body slides
  EXPECT_TRUE(mentions(check(skate), "skating"));
  Motion sunk = m_;
  for (int f = 0; f < sunk.num_frames(); ++f) sunk.transl(f, 1) -= 0.02f;
  EXPECT_TRUE(mentions(check(sunk), "below the floor"));
  Motion bent = m_;
  bent.poses(10, 3 * 4) = -1.0f;  // left knee bent backward
  EXPECT_TRUE(mentions(check(bent), "left_knee"));
}

TEST_F(Checks, ContactLabelAwayFromTheObjectIsCaught) {
  Motion m = m_;
  m.contact(0, 1) = 1;  // labelled at rest, the hand far from the object
  EXPECT_TRUE(mentions(check(m), "contact labelled"));
}

}  // namespace
}  // namespace imos::data
