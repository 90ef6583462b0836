#include "data/choreographer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <stdexcept>

#include "data/program.h"
#include "math/rotation.h"
#include "objects/catalog.h"

namespace imos::data {

namespace {

using objects::Grasp;
using objects::ObjectInfo;

// ---- subjects ---------------------------------------------------------------------------

struct SubjectRow {
  const char* id;
  const char* gender;
  double left;   // left-hand rate
  double speed;  // tempo
  double amplitude;
};
// GRAB's genders (imos-method.md §1.11); s4 and s8 are the left-handers.
const SubjectRow kSubjects[] = {
    {"s1", "male", 0.15, 1.00, 1.00},   {"s2", "male", 0.12, 1.08, 0.95},  {"s3", "female", 0.15, 0.94, 1.05},
    {"s4", "female", 0.85, 1.03, 1.00}, {"s5", "female", 0.15, 0.91, 0.92}, {"s6", "female", 0.12, 1.10, 1.10},
    {"s7", "female", 0.18, 0.97, 1.00}, {"s8", "male", 0.85, 1.05, 0.95},  {"s9", "male", 0.12, 0.90, 1.06},
    {"s10", "male", 0.20, 1.00, 1.02}};

uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}
uint64_t splitmix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// ---- interpolation ----------------------------------------------------------------------

// Quintic Hermite with zero end accelerations: minimum jerk when both end velocities are 0.
template <class T>
T hermite5(const T& p0, const T& v0, const T& p1, const T& v1, double s, double dt) {
  const double s3 = s * s * s, s4 = s3 * s, s5 = s4 * s;
  const double h0 = 1 - 10 * s3 + 15 * s4 - 6 * s5, h1 = s - 6 * s3 + 8 * s4 - 3 * s5;
  const double h4 = -4 * s3 + 7 * s4 - 3 * s5, h5 = 10 * s3 - 15 * s4 + 6 * s5;
  return h0 * p0 + (h1 * dt) * v0 + (h4 * dt) * v1 + h5 * p1;
}
double min_jerk(double s) {
  s = std::clamp(s, 0.0, 1.0);
  return s * s * s * (10 - 15 * s + 6 * s * s);
}
double smooth_ramp(double x, double a, double b) { return min_jerk((x - a) / std::max(1e-9, b - a)); }

struct PoseKey {
  double t = 0;
  Vec3 p = Vec3::Zero();
  Quat q = Quat::Identity();
  bool via = false;
};

// A pose track through keys: positions by C1 quintic Hermite (Catmull-Rom velocities at via
// keys, zero at stops), rotations by slerp with a matching easing.
Rigid eval_track(std::vector<PoseKey> keys, double t) {
  if (keys.empty()) return {};
  for (size_t i = 1; i < keys.size(); ++i)
    if (keys[i].q.dot(keys[i - 1].q) < 0) keys[i].q.coeffs() *= -1;
  if (t <= keys.front().t || keys.size() == 1) return {keys.front().q.toRotationMatrix(), keys.front().p};
  if (t >= keys.back().t) return {keys.back().q.toRotationMatrix(), keys.back().p};
  size_t i = 0;
  while (i + 1 < keys.size() && keys[i + 1].t <= t) ++i;
  const PoseKey &a = keys[i], &b = keys[i + 1];
  const double T = std::max(1e-6, b.t - a.t), s = (t - a.t) / T;
  const auto vel = [&](size_t k) -> Vec3 {
    if (!keys[k].via || k == 0 || k + 1 >= keys.size()) return Vec3::Zero();
    return (keys[k + 1].p - keys[k - 1].p) / std::max(1e-6, keys[k + 1].t - keys[k - 1].t);
  };
  const Vec3 p = hermite5<Vec3>(a.p, vel(i), b.p, vel(i + 1), s, T);
  const double va = (a.via && i > 0) ? 1.0 : 0.0, vb = (b.via && i + 2 < keys.size()) ? 1.0 : 0.0;
  const double e = std::clamp(hermite5<double>(0.0, va, 1.0, vb, s, 1.0), 0.0, 1.0);
  return {a.q.slerp(e, b.q).toRotationMatrix(), p};
}

// Scalar keys with minimum-jerk segments.
struct ScalarKey {
  double t, v;
};
double eval_scalar(const std::vector<ScalarKey>& k, double t) {
  if (k.empty()) return 0;
  if (t <= k.front().t) return k.front().v;
  if (t >= k.back().t) return k.back().v;
  size_t i = 0;
  while (i + 1 < k.size() && k[i + 1].t <= t) ++i;
  return k[i].v + (k[i + 1].v - k[i].v) * min_jerk((t - k[i].t) / std::max(1e-6, k[i + 1].t - k[i].t));
}
void sort_keys(std::vector<ScalarKey>& k) {
  std::stable_sort(k.begin(), k.end(), [](const ScalarKey& a, const ScalarKey& b) { return a.t < b.t; });
}

// Smooth style noise: a few slow sinusoids per channel.
class SmoothNoise {
 public:
  SmoothNoise() = default;
  SmoothNoise(std::mt19937_64& rng, double amp, double fmin, double fmax) {
    std::uniform_real_distribution<double> U(0, 1);
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) {
        f_[c][k] = fmin + (fmax - fmin) * U(rng);
        ph_[c][k] = 2 * M_PI * U(rng);
        a_[c][k] = amp * (0.5 + 0.5 * U(rng)) / 3.0;
      }
  }
  Vec3 operator()(double t) const {
    Vec3 v = Vec3::Zero();
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) v(c) += a_[c][k] * std::sin(2 * M_PI * f_[c][k] * t + ph_[c][k]);
    return v;
  }

 private:
  double f_[3][3] = {}, ph_[3][3] = {}, a_[3][3] = {};
};

// ---- frames -------------------------------------------------------------------------------

// Side frame -> world for a hand with side sign sigma (+1 left, -1 right).
Vec3 side_vec(const Vec3& v, double sigma) { return Vec3(sigma * v.x(), v.y(), v.z()); }
Vec3 side_rotvec(const Vec3& r, double sigma) { return Vec3(r.x(), sigma * r.y(), sigma * r.z()); }
Mat3 rotvec(const Vec3& r) {
  const double a = r.norm();
  return a < 1e-12 ? Mat3::Identity() : axis_rotation(r / a, a);
}
Vec3 horizontal(const Vec3& v) {
  Vec3 h(v.x(), 0, v.z());
  return h.norm() > 1e-9 ? Vec3(h.normalized()) : Vec3(Vec3::UnitZ());
}
Mat3 rot_x(double a) { return axis_rotation(Vec3::UnitX(), a); }
Mat3 rot_y(double a) { return axis_rotation(Vec3::UnitY(), a); }
Mat3 rot_z(double a) { return axis_rotation(Vec3::UnitZ(), a); }

// ---- grasps -----------------------------------------------------------------------------

bool is_tall(const ObjectInfo& o) { return o.size.y() >= 0.75 * std::max(o.size.x(), o.size.z()); }
bool is_elongated(const ObjectInfo& o) { return o.size.x() > 1.8 * std::max(o.size.y(), o.size.z()); }
bool has_handle_x(const ObjectInfo& o) {
  static const char* names[] = {"knife", "hammer", "toothbrush", "fryingpan", "flashlight", "toothpaste", "banana",
                                "scissors", "stapler", "teapot", "mug"};
  for (const char* n : names)
    if (o.name == n) return true;
  return false;
}
bool round_about_y(const ObjectInfo& o) {
  static const char* names[] = {"cup", "waterbottle", "cylinderlarge", "cylindermedium", "cylindersmall", "spherelarge",
                                "spheremedium", "spheresmall", "bowl", "apple", "lightbulb", "wineglass", "doorknob",
                                "toruslarge", "torusmedium", "torussmall"};
  for (const char* n : names)
    if (o.name == n) return true;
  return false;
}

// The grasp of a hand on the resting object, by grasp type and shape (header of
// program_grasp.h). `variant` in [-1, 1] turns the approach about the vertical (side grasps:
// how far round the object the palm faces; top grasps: where the fingers point), `elevation`
// (0, 1, 2) tilts it from horizontal toward straight down; the choreographer tries several and
// keeps a comfortable one.
GraspSpec grasp_spec(const ObjectInfo& o, const HandRig& hand, const Rigid& O, const Vec3& shoulder, bool two_hand_pair,
                     double variant, int elevation, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  const auto u = [&](double a, double b) { return a + (b - a) * U(rng); };
  const double sigma = hand.sigma;
  const Vec3 sz(o.size.x(), o.size.y(), o.size.z());
  const Vec3 centre = O * Vec3(0, 0.5 * sz.y(), 0);
  const Vec3 dh0 = horizontal(centre - shoulder);
  const Vec3 dh = rot_y(-sigma * 0.45 * variant) * dh0;
  GraspSpec s;
  s.finger_pref = dh;
  // Side style (tall objects): the palm faces the midline from the object's outer side,
  // tilted down by up to ~45 degrees; the fingers follow the forearm's line.
  const auto side_grasp = [&](double height, double gap, double opp) {
    const Vec3 h = rot_y(-sigma * (1.3 + 0.45 * variant)) * dh0;
    const double e = 0.4 * elevation;
    s.approach = (std::cos(e) * h - std::sin(e) * Vec3::UnitY()).normalized();
    s.aim = O * Vec3(0, std::min(0.9, height + 0.12 * elevation) * sz.y(), 0);
    s.finger_pref = (s.aim - shoulder).normalized();
    s.palm_gap = gap;
    s.opposition = opp;
  };
  // Top style (flat and long objects): the palm over the object, tilted toward the shoulder.
  const auto top_grasp = [&](const Vec3& local, double gap, double opp) {
    const double e = 0.9 + 0.27 * elevation;
    s.approach = (std::cos(e) * dh - std::sin(e) * Vec3::UnitY()).normalized();
    s.aim = O * local;
    s.palm_gap = gap;
    s.opposition = opp;
  };
  double hx = is_elongated(o) || has_handle_x(o) ? u(0.28, 0.36) * sz.x() : 0.0;
  // A ring is held by its rim, not over its hole: the rim nearest the hand.
  if (o.name.rfind("torus", 0) == 0) hx = ((O.R * Vec3::UnitX()).x() * sigma > 0 ? 1 : -1) * 0.38 * sz.x();
  if (two_hand_pair) {
    // Both hands on opposite sides; flat or long objects from above near their ends.
    const Vec3 xw = O.R * Vec3::UnitX();
    const double side = xw.x() * sigma > 0 ? 1 : -1;
    if (is_tall(o) || o.name == "binoculars" || o.name == "camera" || o.name == "bowl" || o.name == "headphones" ||
        o.name == "cubelarge" || o.name == "pyramidlarge" || o.name == "spherelarge") {
      const double e = 0.3 * elevation, a = 0.2 * variant;
      s.approach = (rot_y(-sigma * a) * Vec3(-sigma * std::cos(e), -std::sin(e), 0)).normalized();
      s.aim = O * Vec3(0, u(0.4, 0.6) * sz.y(), 0) + xw * side * 0.2 * sz.x();
      s.finger_pref = (Vec3::UnitZ() - 0.3 * elevation * Vec3::UnitY()).normalized();
      s.palm_gap = 0.003;
      s.opposition = 0.9;
    } else {
      top_grasp(Vec3(side * u(0.25, 0.33) * sz.x(), sz.y(), 0), 0.003, 0.9);
      s.approach = (s.approach + Vec3(-sigma * 0.35, 0, 0)).normalized();
    }
    return s;
  }
  if (o.name == "teapot") {
    // The handle (+x): palm toward the pot, fingers down around the handle.
    s.aim = O * Vec3(0.45 * sz.x(), 0.55 * sz.y(), 0);
    s.approach = (-(O.R * Vec3::UnitX()) - 0.25 * elevation * Vec3::UnitY()).normalized();
    s.finger_pref = (-Vec3::UnitY() + (0.3 + 0.3 * variant) * dh).normalized();
    s.palm_gap = 0.003;
    s.opposition = 0.9;
    return s;
  }
  switch (o.grasp) {
    case Grasp::kPower:
    case Grasp::kTwoHand:  // a two-handed object held by one hand (offhand): like power
      if (is_tall(o)) side_grasp(u(0.4, 0.55), 0.003, 1.0);
      else top_grasp(Vec3(hx, sz.y(), 0), 0.003, 1.1);
      break;
    case Grasp::kPrecision:
      if (is_tall(o)) side_grasp(u(0.45, 0.6), u(0.008, 0.014), 0.9);
      else top_grasp(Vec3(hx, 0.8 * sz.y(), 0), u(0.008, 0.014), 0.9);
      break;
    case Grasp::kPinch:
      if (is_tall(o)) side_grasp(o.name == "wineglass" ? u(0.2, 0.3) : u(0.3, 0.45), u(0.006, 0.01), 1.0);
      else top_grasp(Vec3(hx, sz.y(), 0), u(0.006, 0.012), 1.0);
      break;
    case Grasp::kLateral:
      top_grasp(Vec3(hx, sz.y(), 0), 0.004, 0.5);
      break;
  }
  // Flat objects (a phone, a knife lying down) are picked up by the fingertips from above:
  // the palm stays clear and the fingers curl down onto the object.
  if (!is_tall(o) && sz.y() < 0.035) {
    s.palm_gap = std::max(s.palm_gap, u(0.018, 0.028));
    s.opposition = std::max(s.opposition, 0.8);
  }
  return s;
}

// ---- the body -------------------------------------------------------------------------------

struct Trunk {
  double lean = 0, twist = 0, knee = 0;  // radians forward, radians world yaw, metres of drop
  Vec3 sway = Vec3::Zero();
};

// The trunk's local rotations: the lean is spread over the hips (pelvis) and the spine, the
// twist mostly over the spine.
void trunk_locals(const Trunk& tr, JointRotations& L) {
  const double l = tr.lean, w = tr.twist;
  L[0] = rot_y(0.3 * w) * rot_x(0.35 * l);
  L[3] = rot_y(0.25 * w) * rot_x(0.25 * l);
  L[6] = rot_y(0.25 * w) * rot_x(0.2 * l);
  L[9] = rot_y(0.2 * w) * rot_x(0.2 * l);
}

// The nearest rotation inside joint j's range shrunk by `margin`: its limited components
// (consistency.h) clamped, the rotation rebuilt from them (swing rotation vector, then twist).
Mat3 project_to_limits(int joint, const Mat3& R, double margin) {
  if (joint_limit_excess(joint, R, margin) <= 0) return R;
  const JointLimit& L = joint_limits()[joint];
  Vec3 c = limit_components(joint, R);
  for (int k = 0; k < 3; ++k) c(k) = std::clamp(c(k), double(L.lo(k)) + margin, double(L.hi(k)) - margin);
  const int a = L.twist_axis;
  Vec3 swing = c;
  swing(a) = 0;
  return rotvec(swing) * axis_rotation(Vec3::Unit(a), c(a));
}

struct ArmState {
  double swivel = 0.35;  // radians, positive = elbow outward
  bool init = false;
  int frames = 0;
};

struct ArmSolve {
  Mat3 collar, shoulder, elbow, wrist;
  Mat3 forearm;  // global rotation of the elbow without the forearm twist (hinge only)
  double cost = 0;
  bool reached = true;
};

// Where the wrist should go: a world position, and an orientation that is world-fixed (R, when
// holding or about to grasp), relative to the forearm (L_rel: a hand moving freely keeps a
// comfortable wrist), or a blend of the two.
struct ArmTarget {
  Vec3 p = Vec3::Zero();
  Mat3 R = Mat3::Identity();
  Mat3 L_rel = Mat3::Identity();
  double w_abs = 1;  // 1: R; 0: forearm * L_rel
  bool exact = true;  // false: a hand not holding anything may deviate to stay inside its range
  double pref_swivel = 0, w_pref = 0;  // a swivel to keep (the resting arm's elbow), and how firmly
  ArmTarget() = default;
  ArmTarget(const Rigid& w) : p(w.t), R(w.R) {}  // NOLINT: a world pose
  Mat3 orientation(const Mat3& forearm) const {
    if (w_abs >= 1) return R;
    const Mat3 rel = forearm * L_rel;
    return w_abs <= 0 ? rel : slerp_matrix(rel, R, w_abs);
  }
};

// One arm to a wrist pose at a given swivel. The forearm's twist (pronation / supination) goes
// to the elbow, proximal to the wrist, so the wrist keeps a pure swing (flexion / deviation).
ArmSolve solve_arm_at(const BodyRig& r, const HandRig& h, const JointFrame& f, const Mat3& collar_local,
                      const ArmTarget& target, double swivel) {
  ArmSolve out;
  out.collar = collar_local;
  const Mat3 Gc = f.R[9] * collar_local;
  const Vec3 pc = f.p[h.collar];
  const Vec3 ps = Gc * (r.rest.row(h.shoulder).transpose().cast<double>() - r.rest.row(h.collar).transpose().cast<double>()) + pc;
  const LimbChain& c = h.arm;
  // The pole is the trunk's down, so a swivel means the same elbow whatever the lean.
  const TwoBoneResult ik = two_bone_ik(ps, c.l1, c.l2, target.p, -(f.R[9] * Vec3::UnitY()), h.sigma * swivel);
  out.reached = ik.reached;
  const LimbRotations lr = solve_limb(c, Gc, ps, ik.mid, ik.end, Gc * c.hinge);
  const Mat3 Ge = Gc * lr.root * lr.mid;
  out.forearm = Ge;
  const Mat3 Lw = Ge.transpose() * target.orientation(Ge);
  Quat swing, twist;
  swing_twist(Quat(Lw).conjugate(), c.d2, &swing, &twist);  // Lw^-1 = S^-1 T^-1, so Lw = T S
  const Quat T = twist.conjugate();
  const double tw = twist_angle(T, c.d2);
  out.shoulder = lr.root;
  out.elbow = lr.mid * T.toRotationMatrix();
  out.wrist = T.toRotationMatrix().transpose() * Lw;
  if (!target.exact) {
    out.elbow = lr.mid * project_to_limits(h.elbow, T.toRotationMatrix(), 0.02);
    out.wrist = project_to_limits(h.wrist, out.wrist, 0.02);
  }
  // Cost: inside the joint limits, the wrist near neutral, little humeral rotation, the elbow
  // neither inside the trunk nor far behind it.
  // Excess over the limits shrunk by a 6-degree margin: the solver keeps clear of the edge.
  const double margin = 0.15;
  const double ew = joint_limit_excess(h.wrist, out.wrist, margin), ee = joint_limit_excess(h.elbow, out.elbow, margin),
               es = joint_limit_excess(h.shoulder, out.shoulder, margin);
  const double wrist_angle = std::acos(std::clamp(0.5 * (out.wrist.trace() - 1), -1.0, 1.0));
  const double sh_twist = twist_angle(Quat(out.shoulder), c.d1);
  const Vec3 e = ik.mid;
  const double inward = std::max(0.0, 0.12 - h.sigma * (e.x() - f.p[9].x()));
  const double behind = std::max(0.0, f.p[9].z() - 0.22 - e.z());
  out.cost = 150 * (ew * ew + ee * ee + es * es) + 0.6 * wrist_angle * wrist_angle + 0.1 * tw * tw +
             0.1 * sh_twist * sh_twist + 30 * inward * inward + 10 * behind * behind +
             0.05 * (swivel - 0.35) * (swivel - 0.35) + (ik.reached ? 0.0 : 5.0 + 50 * (ik.end - target.p).norm());
  return out;
}

ArmSolve solve_arm(const BodyRig& r, const HandRig& h, const JointFrame& f, const ArmTarget& target, ArmState& st,
                   double dt) {
  // Collar: a little elevation and protraction toward high and forward targets.
  const Vec3 d = f.R[9].transpose() * (target.p - f.p[h.shoulder]);
  const double elev = std::clamp(0.25 * std::atan2(d.y(), std::hypot(d.x(), d.z())), -0.05, 0.35);
  const double prot = std::clamp(0.25 * std::atan2(d.z(), std::abs(d.x()) + 0.05), -0.05, 0.3);
  const Mat3 collar = rot_z(h.sigma * elev) * rot_y(-h.sigma * prot);
  double best_cost = 1e30, best_sw = st.swivel;
  // Candidates pay for their distance from the current swivel (hysteresis: no flip-flopping
  // between two near-equal optima).
  const double hyst = st.init ? 0.6 : 0.0;
  const auto consider = [&](double sw) {
    const double c = solve_arm_at(r, h, f, collar, target, sw).cost + hyst * std::abs(sw - st.swivel) +
                     8 * target.w_pref * (sw - target.pref_swivel) * (sw - target.pref_swivel);
    if (c < best_cost) best_cost = c, best_sw = sw;
  };
  if (target.w_pref > 0) consider(target.pref_swivel);
  if (!st.init || ++st.frames % 8 == 0) {
    // A coarse look over the whole range now and then, so a better basin is never missed.
    for (double sw = -1.2; sw <= 2.6; sw += 0.2) consider(sw);
    const double c0 = best_sw;
    for (int k = -2; k <= 2; ++k) consider(c0 + 0.06 * k);
  }
  for (int k = -2; k <= 2; ++k) consider(st.swivel + 0.05 * k);
  // Move toward the best at a bounded rate (2.5 rad/s) so the elbow never jumps.
  const double max_step = st.init ? 2.5 * dt : 10.0;
  st.swivel += std::clamp(best_sw - st.swivel, -max_step, max_step);
  st.init = true;
  return solve_arm_at(r, h, f, collar, target, st.swivel);
}

struct HandPlan {
  bool active = false;   // reaches for the object
  bool planned = false;  // its grasp is known
  double reach_t0 = 0, grasp_t = 0, hold_t0 = 0, release_t = 0;
  HandGrasp grasp;
};

constexpr double kTrunkLag = 0.15;  // seconds

// One take: everything decided from the spec and its seed, then solved frame by frame.
class TakeBuilder {
 public:
  TakeBuilder(const Choreographer& ch, const TakeSpec& spec);
  /// F, the take's length in frames.
  int num_frames() const { return static_cast<int>(std::ceil(end_t_ * fps_)) + 1; }
  /// (F,2) the contact run() stores, from the timeline alone.
  ContactTrack contact() const;
  /// Solves the first `frames` (<= F) frames, each from the ones before it.
  Motion run(int frames, TakeInfo* info);

 private:
  double u(double a, double b) { return a + (b - a) * std::uniform_real_distribution<double>(0, 1)(rng_); }
  Vec3 J(int j) const { return R_.rest.row(j).transpose().cast<double>(); }
  const HandRig& hand(int s) const { return R_.hands[s]; }
  Vec3 pelvis_position(const Trunk& tr) const {
    return root_stand_ + Vec3(0, -tr.knee, -0.10 * std::sin(tr.lean)) + tr.sway;
  }
  JointFrame trunk_frame(const Trunk& tr) const {
    JointRotations L = identity_rotations();
    trunk_locals(tr, L);
    return forward_joints(R_.rest, R_.parents, L, pelvis_position(tr) - J(0));
  }
  Trunk reach_posture(const HandRig& h, const Vec3& wrist) const;
  ArmSolve probe_arm(const HandRig& h, const ArmTarget& wrist) const;
  double arm_cost(const HandRig& h, const Rigid& wrist) const { return probe_arm(h, wrist).cost; }
  Mat3 forearm_relative(const HandRig& h, const Rigid& wrist) const {
    return probe_arm(h, wrist).forearm.transpose() * wrist.R;
  }
  // The hand relative to its forearm in a free key: as grasped, the forearm turned by
  // `pronation` (a rotation about the rest forearm axis, sign by side).
  Mat3 free_hand(int s, double pronation) const {
    return axis_rotation(hand(s).arm.d2, hand(s).sigma * pronation) * hand_in_forearm_[s];
  }
  // How free the object's orientation is at held time tau (0..1), and the pronation there.
  void free_weight(double tau, double* w, double* pronation) const;
  HandGrasp choose_grasp(const HandRig& h, const Rigid& O, bool pair);
  Rigid key_pose(size_t i, const JointFrame& f, const Rigid& rel) const;
  Rigid program_pose(double tau, const JointFrame& f, const Rigid& rel) const;
  void choose_key_yaws(size_t from, size_t to, const std::vector<std::pair<const HandRig*, const HandGrasp*>>& hands);
  void add_trunk_keys(size_t from, size_t to, const HandRig& h, const HandGrasp& g);
  Rigid rest_wrist(const JointFrame& f, int s, double* swivel = nullptr) const;
  void solve_legs(const JointFrame& f, JointRotations& L) const;
  void solve_head(const JointFrame& f, double t, const Vec3& object, JointRotations& L) const;
  void plan_transfer(const Rigid& O_now);
  Rigid assist_target(int s, double t, const Rigid& rest, const Rigid& O_now) const;
  bool holds(int s, double t) const;
  bool head_anchor(const ObjectKey& k) const {
    return k.anchor == Anchor::kMouth || k.anchor == Anchor::kEyes || k.anchor == Anchor::kEar || k.anchor == Anchor::kCrown;
  }

  const Choreographer& ch_;
  TakeSpec spec_;
  SubjectProfile prof_;
  const ObjectInfo& info_;
  const BodyRig& R_;
  std::shared_ptr<const ObjectGeometry> geo_;
  uint64_t seed_;
  std::mt19937_64 rng_, prog_rng_;
  double fps_, dt_, th_;
  bool two_hand_ = false, transfer_ = false, round_ = false;
  int acting_ = 1;
  double sigma_ = -1;
  Style style_;
  Program prog_;
  Rigid O_rest_;
  Vec3 centre_local_;
  std::vector<Vec3> corners_;
  Vec3 root_stand_, sternum_;
  std::array<Vec3, 2> ankle_;
  std::array<Mat3, 2> foot_R_;
  std::array<double, 2> arm_abd_, elbow_flex_, arm_fwd_;
  double eye_height_ = 1.6;
  JointFrame stand_;
  std::vector<double> key_yaw_;
  std::vector<Mat3> key_free_;           // free keys: the base orientation (world)
  std::array<Mat3, 2> hand_in_forearm_;  // each holding hand's wrist relative to its forearm at the grasp
  HandPlan plan_[2];
  double reach_t0_ = 0, grasp_t_ = 0, close_d_ = 0.24, hold_t0_ = 0, release_t_ = 0, retreat_d_ = 1, end_t_ = 0;
  std::vector<ScalarKey> lean_, twist_, knee_, prog_lean_, prog_twist_, prog_knee_;
  SmoothNoise sway_noise_, trunk_noise_, head_noise_, hand_noise_;
  double breath_f_ = 0.25, breath_ph_ = 0;
  std::array<FingerPose, 2> relaxed_;
};

// The subject's profile, with the take's own shape when it brings one.
SubjectProfile profile_for(const TakeSpec& spec) {
  SubjectProfile p = subject_profile(spec.subject);
  if (spec.betas.size() == 0) return p;
  if (spec.betas.size() != kNumBetas || !spec.betas.allFinite())
    throw std::invalid_argument("betas: expected " + std::to_string(kNumBetas) + " finite values, got " +
                                std::to_string(spec.betas.size()));
  p.betas = spec.betas;
  return p;
}

TakeBuilder::TakeBuilder(const Choreographer& ch, const TakeSpec& spec)
    : ch_(ch),
      spec_(spec),
      prof_(profile_for(spec)),
      info_(objects::find_object(spec.object)),
      R_(spec.betas.size() ? ch.rig_for_betas(prof_.betas) : ch.rig(spec.subject)),
      geo_(ch.object(spec.object)),
      seed_(take_seed(spec)),
      rng_(seed_),
      prog_rng_(splitmix(seed_ ^ 0x5151)),
      fps_(ch.options().fps),
      dt_(1.0 / ch.options().fps),
      th_(ch.options().table_height) {
  // Who acts, how fast, how big.
  two_hand_ = info_.hands == 2 && spec.intent != "offhand";
  transfer_ = spec.intent == "offhand";
  round_ = round_about_y(info_);
  const bool left = u(0, 1) < prof_.left_hand_rate;
  acting_ = left ? 0 : 1;
  sigma_ = left ? 1 : -1;
  style_.speed = prof_.speed * u(0.88, 1.12);
  style_.amplitude = prof_.amplitude * u(0.8, 1.2);
  style_.repeats = u(0.8, 1.25);
  style_.rng = &prog_rng_;
  prog_ = make_program(spec.intent, info_, style_);
  key_yaw_.assign(prog_.keys.size(), 0.0);
  key_free_.assign(prog_.keys.size(), Mat3::Identity());

  // Standing: feet planted a little apart and turned out, knees soft.
  for (int s = 0; s < 2; ++s) {
    const int ankle = s == 0 ? 7 : 8;
    const double out = s == 0 ? 1 : -1;
    ankle_[s] = Vec3(J(ankle).x() + out * u(0.0, 0.03), R_.sole_below_ankle[s] + 0.002, J(ankle).z() + u(-0.04, 0.04));
    foot_R_[s] = rot_y(out * u(0.02, 0.22));
    // The CMU subjects rest with the elbows bent ~40 degrees and the arms ~90 degrees down.
    arm_abd_[s] = u(1.3, 1.45);
    elbow_flex_[s] = u(0.5, 0.75);
    arm_fwd_[s] = u(-0.05, 0.12);
  }
  root_stand_ = Vec3(0, J(0).y() + (ankle_[0].y() - J(7).y()) - u(0.008, 0.015), 0);
  stand_ = trunk_frame(Trunk{});
  sternum_ = stand_.p[9] + Vec3(0, 0.04, 0.10);
  eye_height_ = landmark(stand_, R_.head.eyes).y();

  // The object on the table, in front and toward the acting hand; handles toward that hand.
  double yaw;
  if (has_handle_x(info_)) yaw = (sigma_ > 0 ? 0.0 : M_PI) + sigma_ * u(0.0, 0.45);
  else if (info_.name == "flute" || info_.name == "gamecontroller") yaw = u(-0.12, 0.12);
  else if (round_) yaw = u(-M_PI, M_PI);
  else if (info_.name == "camera" || info_.name == "binoculars" || info_.name == "headphones" || info_.name == "phone") yaw = u(-0.25, 0.25);
  else yaw = u(-0.5, 0.5);
  O_rest_.R = rot_y(yaw);
  const ChoreographerOptions& opt = ch.options();
  const double z = std::max(opt.table_edge + 0.35 * std::max(info_.size.x(), info_.size.z()) + 0.05, u(0.26, 0.34));
  double x = two_hand_ ? u(-0.03, 0.03) : sigma_ * u(0.07, 0.17);
  if (!two_hand_ && has_handle_x(info_)) {
    const Vec3 handle = O_rest_.R * Vec3(0.32 * info_.size.x(), 0, 0);
    x -= handle.x() - sigma_ * 0.04;  // the handle, not the centre, at the hand's side
  }
  O_rest_.t = Vec3(x, th_, z);
  centre_local_ = Vec3(0, 0.5 * info_.size.y(), 0);
  const Eigen::AlignedBox3d& b = geo_->box;
  for (int k = 0; k < 8; ++k)
    corners_.emplace_back(k & 1 ? b.max().x() : b.min().x(), k & 2 ? b.max().y() : b.min().y(), k & 4 ? b.max().z() : b.min().z());

  // Timeline (seconds).
  const double sp = style_.speed;
  // Calibrated on the CMU clips (docs/dataset.md): a reach to a table lasts 0.7-0.85 s to the
  // grasp and peaks at 1.1-1.35 m/s at the wrist; the return takes 0.8-1.2 s.
  reach_t0_ = u(0.35, 0.7) / sp;
  const double dist = (O_rest_ * centre_local_ - rest_wrist(stand_, acting_).t).norm();  // from the A-pose hand
  const double reach_d = std::max(0.45, dist / 0.62) / sp * u(0.92, 1.08);
  grasp_t_ = reach_t0_ + reach_d;
  close_d_ = 0.18 / sp;
  hold_t0_ = grasp_t_ + close_d_ + 0.03;  // the fingers close once the hand has arrived
  // Held moves at human speed: at most 0.45 m/s on average between two keys (a minimum-jerk
  // move peaks at 1.9x its average), as in the CMU clips' holds (0.6-1.1 m/s peaks).
  {
    std::vector<double> times(prog_.keys.size(), 0.0);
    Vec3 prev = O_rest_.t;
    for (size_t i = 1; i < prog_.keys.size(); ++i) {
      const Vec3 p = key_pose(i, stand_, Rigid{}).t;
      times[i] = times[i - 1] + std::max(prog_.keys[i].t - prog_.keys[i - 1].t, (p - prev).norm() / 0.45);
      prev = p;
    }
    prog_ = retimed(prog_, times);
  }
  release_t_ = hold_t0_ + prog_.duration;
  retreat_d_ = (0.55 + 0.6 * dist) / sp * u(0.92, 1.1);
  end_t_ = release_t_ + 0.34 / sp + retreat_d_ + u(0.3, 0.6) / sp;

  // Grasps at the table.
  HandPlan& p = plan_[acting_];
  p.active = p.planned = true;
  p.reach_t0 = reach_t0_;
  p.grasp_t = grasp_t_;
  p.hold_t0 = hold_t0_;
  p.release_t = release_t_;
  p.grasp = choose_grasp(hand(acting_), O_rest_, two_hand_);
  if (two_hand_) {
    HandPlan& q = plan_[1 - acting_];
    q = p;
    q.reach_t0 = reach_t0_ + u(0.0, 0.08) / sp;
    q.grasp_t = q.reach_t0 + reach_d;
    q.grasp = choose_grasp(hand(1 - acting_), O_rest_, true);
  }
  if (transfer_) {
    HandPlan& q = plan_[1 - acting_];
    q.active = true;
    q.grasp_t = hold_t0_ + prog_.transfer_grasp;
    q.hold_t0 = q.grasp_t + close_d_ + 0.03;
    // It starts reaching once the object waits at the transfer point, and holds before the
    // acting hand lets go.
    q.reach_t0 = std::max(q.grasp_t - 0.75 / sp, hold_t0_ + prog_.transfer_arrive + 0.02);
    q.release_t = release_t_;
    plan_[acting_].release_t = std::max(hold_t0_ + prog_.transfer_release, q.hold_t0 + 0.08);
  }

  for (int s : {0, 1})
    if (plan_[s].planned) hand_in_forearm_[s] = forearm_relative(hand(s), plan_[s].grasp.wrist);
  // Comfortable yaws for the held keys, and the trunk posture each one needs.
  size_t last_acting = prog_.keys.size();
  if (transfer_) {
    last_acting = 0;
    while (last_acting < prog_.keys.size() && hold_t0_ + prog_.keys[last_acting].t <= plan_[acting_].release_t) ++last_acting;
  }
  std::vector<std::pair<const HandRig*, const HandGrasp*>> holders = {{&hand(acting_), &plan_[acting_].grasp}};
  if (two_hand_) holders.push_back({&hand(1 - acting_), &plan_[1 - acting_].grasp});
  choose_key_yaws(1, last_acting, holders);
  const Trunk zero;
  lean_ = {{0, 0}, {reach_t0_, 0}};
  twist_ = {{0, 0}, {reach_t0_, 0}};
  knee_ = {{0, 0}, {reach_t0_, 0}};
  Trunk at_grasp = reach_posture(hand(acting_), plan_[acting_].grasp.wrist.t);
  if (two_hand_) {
    const Trunk t2 = reach_posture(hand(1 - acting_), plan_[1 - acting_].grasp.wrist.t);
    at_grasp.lean = std::max(at_grasp.lean, t2.lean);
    at_grasp.twist = 0.5 * (at_grasp.twist + t2.twist);
    at_grasp.knee = std::max(at_grasp.knee, t2.knee);
  }
  for (double t : {grasp_t_, hold_t0_}) {
    lean_.push_back({t, at_grasp.lean});
    twist_.push_back({t, at_grasp.twist});
    knee_.push_back({t, at_grasp.knee});
  }
  add_trunk_keys(1, last_acting, hand(acting_), plan_[acting_].grasp);
  if (transfer_) {
    // Upright while the other hand takes over; its own keys come when it plans its grasp.
    lean_.push_back({plan_[1 - acting_].grasp_t, 0});
    twist_.push_back({plan_[1 - acting_].grasp_t, 0});
    knee_.push_back({plan_[1 - acting_].grasp_t, 0});
  } else {
    // Still leaning while the hand lets go, then straightening up during the return.
    lean_.push_back({release_t_ + 0.15, lean_.back().v});
    twist_.push_back({release_t_ + 0.15, twist_.back().v});
    knee_.push_back({release_t_ + 0.15, knee_.back().v});
  }
  for (auto* k : {&lean_, &twist_, &knee_}) k->push_back({release_t_ + 0.1 + 0.85 * retreat_d_, 0});
  for (auto* k : {&lean_, &twist_, &knee_}) sort_keys(*k);
  for (const PostureKey& k : prog_.posture) {
    prog_lean_.push_back({hold_t0_ + k.t, k.lean});
    prog_twist_.push_back({hold_t0_ + k.t, k.twist * sigma_});
    prog_knee_.push_back({hold_t0_ + k.t, k.knee});
  }

  // Style noise.
  sway_noise_ = SmoothNoise(rng_, 0.006, 0.15, 0.35);
  trunk_noise_ = SmoothNoise(rng_, 0.012, 0.15, 0.4);
  head_noise_ = SmoothNoise(rng_, 0.025, 0.1, 0.4);
  hand_noise_ = SmoothNoise(rng_, 0.008, 0.2, 0.7);
  breath_f_ = u(0.22, 0.32);
  breath_ph_ = u(0, 2 * M_PI);
  relaxed_ = {relaxed_fingers(hand(0), u(0.8, 1.2)), relaxed_fingers(hand(1), u(0.8, 1.2))};
}

Trunk TakeBuilder::reach_posture(const HandRig& h, const Vec3& wrist) const {
  Trunk tr;
  const Vec3 rel = wrist - root_stand_;
  const double az = std::atan2(h.sigma * rel.x(), std::max(0.05, rel.z()));  // toward the hand's side
  tr.twist = std::clamp(0.3 * az, -0.3, 0.3) * h.sigma;
  const double reach = 0.96 * (h.arm.l1 + h.arm.l2);
  // A little lean is natural for anything low on the table in front, more when the arm is short.
  const double comfort = std::clamp((rel.z() - 0.15) / 0.35, 0.0, 1.0) * std::clamp((1.25 - wrist.y()) / 0.4, 0.0, 1.0) * 0.08;
  // Lean (up to 0.5 rad) and bend the knees (up to 6 cm) together, the knees taking more of
  // low targets: the CMU subjects keep the spine within ~15 degrees.
  const double low = std::clamp((1.05 - wrist.y()) / 0.25, 0.0, 1.0);
  const auto posture = [&](double s) {
    Trunk p = tr;
    p.lean = comfort + s * (0.5 - comfort);
    p.knee = s * (0.015 + 0.045 * low);
    return p;
  };
  double lo = 0, hi = 1;
  if ((trunk_frame(posture(0)).p[h.shoulder] - wrist).norm() > reach) {
    for (int it = 0; it < 12; ++it) {
      const double mid = 0.5 * (lo + hi);
      ((trunk_frame(posture(mid)).p[h.shoulder] - wrist).norm() > reach ? lo : hi) = mid;
    }
  } else {
    hi = 0;
  }
  const Trunk out = posture(hi);
  tr.lean = out.lean;
  tr.knee = out.knee;
  return tr;
}

ArmSolve TakeBuilder::probe_arm(const HandRig& h, const ArmTarget& wrist) const {
  const JointFrame f = trunk_frame(reach_posture(h, wrist.p));
  ArmState st;
  return solve_arm(R_, h, f, wrist, st, dt_);
}

HandGrasp TakeBuilder::choose_grasp(const HandRig& h, const Rigid& O, bool pair) {
  // Several approaches around the object; keep one of the comfortable ones (a random pick
  // among those close to the best, for variety) whose fingers close on the surface.
  const Vec3 shoulder = stand_.p[h.shoulder];
  std::vector<std::pair<double, GraspSpec>> cands;
  const double jitter = u(-0.15, 0.15);
  // The held program's most demanding key (the highest one): a grasp must also suit it, or the
  // hand arrives at the mouth or overhead with an impossible wrist (best of a few yaws for a
  // round object).
  size_t peak = 0;
  double peak_y = -1e9;
  for (size_t i = 1; i < prog_.keys.size(); ++i) {
    if (prog_.keys[i].hand_oriented || prog_.keys[i].free) continue;
    const double y = key_pose(i, stand_, Rigid{}).t.y();
    if (y > peak_y && y > O.t.y() + 0.2) peak_y = y, peak = i;
  }
  const auto cost_of = [&](const GraspSpec& s) {
    const Rigid W = place_hand(R_, h.side, *geo_, O, s);
    double c = arm_cost(h, W);
    if (peak > 0) {
      const Rigid rel = W.inverse() * O;
      double best = 1e30;
      const double saved = key_yaw_[peak];
      for (double y : round_ ? std::vector<double>{-2.1, -1.05, 0.0, 1.05, 2.1, 3.14} : std::vector<double>{-0.5, 0.0, 0.5}) {
        key_yaw_[peak] = y;
        best = std::min(best, arm_cost(h, key_pose(peak, stand_, rel) * rel.inverse()));
      }
      key_yaw_[peak] = saved;
      c += best;
    }
    return c;
  };
  for (int e = 0; e < 3; ++e) {
    for (double v : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
      GraspSpec s = grasp_spec(info_, h, O, shoulder, pair, std::clamp(v + jitter, -1.0, 1.0), e, rng_);
      cands.push_back({cost_of(s), s});
      // The same with the fingers more level (carried up to the face) and further down.
      const Vec3 f0 = s.finger_pref.normalized();
      s.finger_pref = horizontal(f0);
      cands.push_back({cost_of(s) + 0.02, s});
      s.finger_pref = (f0 - 0.5 * Vec3::UnitY()).normalized();
      cands.push_back({cost_of(s) + 0.02, s});
    }
  }
  std::stable_sort(cands.begin(), cands.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  size_t near = 1;
  while (near < cands.size() && cands[near].first <= cands[0].first + 0.08) ++near;
  std::swap(cands[0], cands[std::min(near - 1, static_cast<size_t>(u(0, 1) * near))]);
  HandGrasp best;
  double best_score = -1e30;
  for (size_t i = 0; i < cands.size() && i < 6; ++i) {
    const HandGrasp g = plan_grasp(R_, h.side, *geo_, O, cands[i].second);
    if (g.clearance > -0.0005 && g.touching >= 3) return g;
    const double score = std::min(g.clearance, 0.0) * 1000 + g.touching;  // least bad, if none is good
    if (score > best_score) best_score = score, best = g;
  }
  return best;
}

Rigid TakeBuilder::key_pose(size_t i, const JointFrame& f, const Rigid& rel) const {
  const ObjectKey& k = prog_.keys[i];
  Mat3 Rk;
  if (k.hand_oriented) {
    const HandRig& h = hand(acting_);
    const Mat3 frame = hand_frame(h, side_vec(k.palm, sigma_), side_vec(k.fingers, sigma_));
    Rk = wrist_rotation_for_frame(h, frame) * rel.R;
  } else if (k.free) {
    Rk = rotvec(side_rotvec(k.tilt, sigma_)) * key_free_[i];
  } else {
    Rk = rotvec(side_rotvec(k.tilt, sigma_)) * rot_y(key_yaw_[i]) * O_rest_.R;
  }
  const Vec3 off = side_vec(k.offset, sigma_);
  Rigid o;
  o.R = Rk;
  if (k.anchor == Anchor::kRest) {
    o.t = O_rest_.t + off;
    if (!k.tilt.isZero() || k.align == Align::kBottom) {
      double low = 1e9;
      for (const Vec3& c : corners_) low = std::min(low, (Rk * c).y());
      o.t.y() = th_ + k.offset.y() - low;
    }
    return o;
  }
  Vec3 anchor = sternum_;
  switch (k.anchor) {
    case Anchor::kPartner: anchor = sternum_ + Vec3(0, 0, two_hand_ ? 0.40 : 0.52); break;
    case Anchor::kMouth: anchor = landmark(f, R_.head.mouth); break;
    case Anchor::kEyes: anchor = landmark(f, R_.head.eyes); break;
    case Anchor::kEar: anchor = landmark(f, sigma_ > 0 ? R_.head.left_ear : R_.head.right_ear); break;
    case Anchor::kCrown: anchor = landmark(f, R_.head.crown); break;
    default: break;
  }
  // The object's extreme point along a direction (the middle of that face of its rotated box).
  const auto extreme = [&](const Vec3& dir) {
    double m = -1e9;
    for (const Vec3& c : corners_) m = std::max(m, (Rk * (c - centre_local_)).dot(dir));
    Vec3 acc = Vec3::Zero();
    int n = 0;
    for (const Vec3& c : corners_) {
      const Vec3 w = Rk * (c - centre_local_);
      if (w.dot(dir) > m - 0.002) acc += w, ++n;
    }
    return Vec3(acc / std::max(1, n));
  };
  Vec3 centre = anchor + off;
  if (k.align == Align::kNear) centre -= extreme(side_vec(k.near_dir, sigma_));
  if (k.align == Align::kBottom) centre -= extreme(-Vec3::UnitY());
  o.t = centre - Rk * centre_local_;
  return o;
}

Rigid TakeBuilder::program_pose(double tau, const JointFrame& f, const Rigid& rel) const {
  std::vector<PoseKey> keys;
  for (size_t i = 0; i < prog_.keys.size(); ++i) {
    const Rigid o = key_pose(i, f, rel);
    keys.push_back({prog_.keys[i].t, o.t, Quat(o.R), prog_.keys[i].via});
  }
  Rigid o = eval_track(keys, tau);
  // Oscillations about the object centre.
  Vec3 dp = Vec3::Zero(), dr = Vec3::Zero();
  for (const Oscillation& s : prog_.oscillations) {
    if (tau <= s.t0 || tau >= s.t1) continue;
    const double ramp = std::min({0.3, 1.0 / s.freq, 0.5 * (s.t1 - s.t0)});
    const double env = smooth_ramp(tau, s.t0, s.t0 + ramp) * (1 - smooth_ramp(tau, s.t1 - ramp, s.t1));
    const double ph = 2 * M_PI * s.freq * (tau - s.t0) + s.phase;
    const double w = s.rectified ? 0.5 * (1 - std::cos(ph)) : std::sin(ph);
    dp += env * w * side_vec(s.translate, sigma_);
    dr += env * w * side_rotvec(s.rotate, sigma_);
  }
  const Vec3 c = o * centre_local_;
  o.R = rotvec(dr) * o.R;
  o.t = c + dp - o.R * centre_local_;
  return o;
}

void TakeBuilder::free_weight(double tau, double* w, double* pronation) const {
  const auto& k = prog_.keys;
  *w = 0;
  *pronation = 0;
  if (k.empty() || tau <= k.front().t) return;
  size_t i = 0;
  while (i + 1 < k.size() && k[i + 1].t <= tau) ++i;
  if (i + 1 >= k.size()) {
    *w = k.back().free ? 1 : 0;
    *pronation = k.back().pronation;
    return;
  }
  const double e = min_jerk((tau - k[i].t) / std::max(1e-6, k[i + 1].t - k[i].t));
  *w = (k[i].free ? 1 - e : 0) + (k[i + 1].free ? e : 0);
  *pronation = (1 - e) * k[i].pronation + e * k[i + 1].pronation;
}

void TakeBuilder::choose_key_yaws(size_t from, size_t to,
                                  const std::vector<std::pair<const HandRig*, const HandGrasp*>>& holders) {
  // A round object can be held at any yaw, another one within +-35 degrees of how it was
  // picked up: take the yaw the arms find most comfortable, without spinning between keys.
  std::vector<double> cands;
  if (round_) {
    for (int k = 0; k < 12; ++k) cands.push_back(-M_PI + k * M_PI / 6);
  } else {
    cands = {-0.6, -0.3, 0.0, 0.3, 0.6};
  }
  for (size_t i = from; i < to && i < prog_.keys.size(); ++i) {
    if (prog_.keys[i].hand_oriented) continue;
    if (prog_.keys[i].free) {
      // The hand keeps its forearm-relative pose: iterate orientation <-> wrist position.
      const HandRig& h = *holders[0].first;
      const HandGrasp& g = *holders[0].second;
      const int s = h.side == body::Side::kLeft ? 0 : 1;
      const ObjectKey& k = prog_.keys[i];
      Mat3 Rb = i > 0 ? key_pose(i - 1, stand_, g.object_in_wrist).R : O_rest_.R;
      const Mat3 T = rotvec(side_rotvec(k.tilt, sigma_));
      Rb = T.transpose() * Rb;
      for (int it = 0; it < 4; ++it) {
        key_free_[i] = Rb;
        const Rigid O = key_pose(i, stand_, g.object_in_wrist);
        Rigid W = O * g.object_in_wrist.inverse();
        const ArmSolve a = probe_arm(h, W);
        W.R = a.forearm * free_hand(s, k.pronation);
        Rb = T.transpose() * (W.R * g.object_in_wrist.R);
      }
      key_free_[i] = Rb;
      key_yaw_[i] = key_yaw_[i - 1];
      continue;
    }
    const double prev = key_yaw_[i - 1];
    double best = 1e30, best_yaw = prev;
    std::vector<double> tries = cands;
    tries.push_back(prev);
    for (double y : tries) {
      double dy = std::remainder(y - prev, 2 * M_PI);
      const double yy = prev + dy;
      key_yaw_[i] = yy;
      const Rigid O = key_pose(i, stand_, holders[0].second->object_in_wrist);
      double c = 0.6 * dy * dy;
      for (const auto& [h, g] : holders) c += arm_cost(*h, O * g->object_in_wrist.inverse());
      if (c < best) best = c, best_yaw = yy;
    }
    key_yaw_[i] = best_yaw;
  }
}

void TakeBuilder::add_trunk_keys(size_t from, size_t to, const HandRig& h, const HandGrasp& g) {
  for (size_t i = from; i < to && i < prog_.keys.size(); ++i) {
    const ObjectKey& k = prog_.keys[i];
    const Rigid O = key_pose(i, stand_, g.object_in_wrist);
    const Trunk tr = head_anchor(k) ? Trunk{} : reach_posture(h, O * g.object_in_wrist.inverse().t);
    const double t = hold_t0_ + k.t;
    lean_.push_back({t, tr.lean});
    twist_.push_back({t, tr.twist});
    knee_.push_back({t, tr.knee});
  }
}

Rigid TakeBuilder::rest_wrist(const JointFrame& f, int s, double* swivel) const {
  // The relaxed A-pose: arm down and a little out, elbow soft, palm toward the thigh.
  const HandRig& h = hand(s);
  const Mat3 Ls = rot_z(-h.sigma * arm_abd_[s]) * rot_y(-h.sigma * arm_fwd_[s]);
  const Mat3 Le = axis_rotation(h.arm.hinge, elbow_flex_[s]);
  const Mat3 Gs = f.R[9] * Ls;
  const Vec3 ps = f.R[9] * (J(h.shoulder) - J(h.collar)) + f.p[h.collar];
  const Vec3 pe = Gs * (J(h.elbow) - J(h.shoulder)) + ps;
  const Mat3 Ge = Gs * Le;
  const Vec3 pw = Ge * (J(h.wrist) - J(h.elbow)) + pe;
  if (swivel) {
    // The swivel that puts two_bone_ik's elbow where the A-pose has it.
    const Vec3 u = (pw - ps).normalized();
    const Vec3 down = -(f.R[9] * Vec3::UnitY());
    Vec3 p = down - down.dot(u) * u;
    p.normalize();
    const Vec3 e = (pe - ps) - (pe - ps).dot(u) * u;
    *swivel = h.sigma * std::atan2(u.cross(p).dot(e), p.dot(e));
  }
  return Rigid{Ge, pw};
}

void TakeBuilder::solve_legs(const JointFrame& f, JointRotations& L) const {
  for (int s = 0; s < 2; ++s) {
    const LimbChain& c = R_.legs[s];
    const Vec3 hip = f.p[c.root];
    const Vec3 fwd = foot_R_[s] * Vec3::UnitZ();
    const Vec3 pole = (fwd + Vec3((s == 0 ? 1 : -1) * 0.15, 0, 0)).normalized();
    const TwoBoneResult ik = two_bone_ik(hip, c.l1, c.l2, ankle_[s], pole, 0.0);
    const LimbRotations lr = solve_limb(c, f.R[0], hip, ik.mid, ik.end, f.R[0] * Vec3::UnitX());
    L[c.root] = lr.root;
    L[c.mid] = lr.mid;
    // The foot keeps its planted orientation (flat on the floor).
    L[c.end] = (f.R[0] * lr.root * lr.mid).transpose() * foot_R_[s];
    L[s == 0 ? 10 : 11] = Mat3::Identity();
  }
}

void TakeBuilder::solve_head(const JointFrame& f, double t, const Vec3& object, JointRotations& L) const {
  // Where the head looks: the object from just before the reach until after the return (or
  // what the program's head keys say during the held phase), the table ahead otherwise.
  const Vec3& look_target_ = object;
  const double tau = t - hold_t0_;
  const Vec3 ahead(0, eye_height_ - 0.25, 2.0), partner(0, eye_height_ - 0.05, 1.0);
  Vec3 target = look_target_;
  double wlook = 1;
  Vec3 posture = Vec3::Zero();
  if (tau >= 0 && t <= release_t_ + 0.35) {
    for (const HeadKey& k : prog_.head) {
      const double w = smooth_ramp(tau, k.t - 0.5, k.t);
      if (w <= 0) continue;
      Vec3 kt = look_target_;
      double kw = 1;
      if (k.look == Look::kPartner) kt = partner;
      if (k.look == Look::kAhead) kt = ahead;
      if (k.look == Look::kPosture) kw = 0;
      const Vec3 kp(k.posture.x(), sigma_ * k.posture.y(), -sigma_ * k.posture.z());
      target += w * (kt - target);
      wlook += w * (kw - wlook);
      posture += w * (kp - posture);
    }
  }
  const double on = smooth_ramp(t, reach_t0_ - 0.35, reach_t0_ + 0.1) * (1 - smooth_ramp(t, release_t_ + 0.35, release_t_ + 0.9));
  target = ahead + on * (target - ahead);
  wlook = wlook + (1 - on) * (1 - wlook);
  const Vec3 hn = head_noise_(t);
  posture += Vec3(hn.x(), hn.y(), 0.4 * hn.z());
  double yaw = 0, pitch = 0;
  if (wlook > 0) {
    const Vec3 eyes = landmark(f, R_.head.eyes);
    const Vec3 d = f.R[9].transpose() * (target - eyes);
    yaw = std::clamp(std::atan2(d.x(), d.z()), -1.1, 1.1) * wlook;
    pitch = std::clamp(std::atan2(-d.y(), std::hypot(d.x(), d.z())), -0.6, 0.95) * wlook;
  }
  L[12] = rot_y(0.35 * yaw) * rot_x(0.4 * pitch);
  L[15] = rot_y(0.65 * yaw) * rot_x(0.6 * pitch) * rotvec(posture);
}

void TakeBuilder::plan_transfer(const Rigid& Ot) {
  // The other hand takes the object where the acting hand holds it still (its actual pose,
  // which stays put until after the handover): mirror the acting hand's grasp across the
  // object's centre (world x).
  HandPlan& q = plan_[1 - acting_];
  const HandGrasp& ga = plan_[acting_].grasp;
  const HandRig& H = hand(acting_);
  const Rigid Wa = Ot * ga.object_in_wrist.inverse();
  const Vec3 na = Wa.R * H.frame0.col(2), fa = Wa.R * H.frame0.col(0);
  const Vec3 pa = Wa * H.palm0 - Wa.R * H.wrist0;
  const Vec3 c = Ot * centre_local_;
  const HandRig& HB = hand(1 - acting_);
  std::vector<std::pair<double, GraspSpec>> cands;
  for (double yaw : {0.0, -0.35, 0.35, -0.7, 0.7, -1.05, 1.05}) {
    // Turned about the vertical through the object's centre, for a comfortable receiving wrist.
    const Mat3 Ry = rot_y(yaw);
    GraspSpec gs;
    gs.approach = Ry * Vec3(-na.x(), na.y(), na.z());
    gs.finger_pref = Ry * Vec3(-fa.x(), fa.y(), fa.z());
    gs.aim = c + Ry * (Vec3(2 * c.x() - pa.x(), pa.y(), pa.z()) - c);
    gs.palm_gap = 0.004;
    gs.opposition = 0.9;
    cands.push_back({arm_cost(HB, place_hand(R_, HB.side, *geo_, Ot, gs)) + 0.3 * yaw * yaw, gs});
  }
  std::stable_sort(cands.begin(), cands.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  // The most comfortable one whose fingers close on the object without entering it.
  double best_score = -1e30;
  for (size_t i = 0; i < cands.size() && i < 5; ++i) {
    const HandGrasp g = plan_grasp(R_, HB.side, *geo_, Ot, cands[i].second);
    const double score = std::min(g.clearance, 0.0) * 1000 + std::min(g.touching, 3);
    if (score > best_score) best_score = score, q.grasp = g;
    if (g.clearance > -0.0005 && g.touching >= 3) break;
  }
  q.planned = true;
  hand_in_forearm_[1 - acting_] = forearm_relative(HB, q.grasp.wrist);
  // Its keys: yaws and trunk posture for the rest of the program.
  size_t first = 0;
  while (first < prog_.keys.size() && hold_t0_ + prog_.keys[first].t <= plan_[acting_].release_t) ++first;
  choose_key_yaws(std::max<size_t>(first, 1), prog_.keys.size(), {{&hand(1 - acting_), &q.grasp}});
  add_trunk_keys(first, prog_.keys.size(), hand(1 - acting_), q.grasp);
  lean_.push_back({release_t_ + 0.15, lean_.back().v});
  twist_.push_back({release_t_ + 0.15, twist_.back().v});
  knee_.push_back({release_t_ + 0.15, knee_.back().v});
  for (auto* k : {&lean_, &twist_, &knee_}) sort_keys(*k);
}

Rigid TakeBuilder::assist_target(int s, double t, const Rigid& rest, const Rigid& O_now) const {
  // The assisting hand: rest -> keys near the object (palm point at centre + offset) -> rest.
  const HandRig& h = hand(s);
  const double sp = style_.speed;
  std::vector<PoseKey> keys;
  const double a0 = hold_t0_ + prog_.assist.front().t, a1 = hold_t0_ + prog_.assist.back().t;
  keys.push_back({a0 - 0.7 / sp, rest.t, Quat(rest.R), false});
  for (const AssistKey& k : prog_.assist) {
    const Mat3 Rw = wrist_rotation_for_frame(h, hand_frame(h, side_vec(k.palm, sigma_), side_vec(k.fingers, sigma_)));
    const Vec3 palm = O_now * centre_local_ + side_vec(k.offset, sigma_);
    keys.push_back({hold_t0_ + k.t, palm - Rw * (h.palm0 - h.wrist0), Quat(Rw), k.via});
  }
  keys.push_back({a1 + 0.8 / sp, rest.t, Quat(rest.R), false});
  Rigid target = eval_track(keys, t);
  const Oscillation& ao = prog_.assist_oscillation;
  const double at = t - hold_t0_;
  if (ao.freq > 0 && at > ao.t0 && at < ao.t1) {
    const double ramp = std::min(0.3, 0.5 * (ao.t1 - ao.t0));
    const double env = smooth_ramp(at, ao.t0, ao.t0 + ramp) * (1 - smooth_ramp(at, ao.t1 - ramp, ao.t1));
    const double ph = 2 * M_PI * ao.freq * (at - ao.t0);
    const Vec3 circ = side_vec(Vec3(ao.translate.x() * std::sin(ph), ao.translate.y() * std::sin(ph), ao.translate.z() * std::cos(ph)), sigma_);
    const Vec3 palm = target * h.palm0 - target.R * h.wrist0;
    target.R = rotvec(env * std::sin(ph) * side_rotvec(ao.rotate, sigma_)) * target.R;
    target.t = palm + env * circ - target.R * (h.palm0 - h.wrist0);
  }
  return target;
}

// Whether hand s holds the object at time t. The other hand of an offhand take plans its grasp
// (plan_transfer) on the first frame of its reach.
bool TakeBuilder::holds(int s, double t) const {
  const HandPlan& p = plan_[s];
  const bool planned = p.planned || (transfer_ && s != acting_ && t >= p.reach_t0);
  return p.active && planned && t >= p.grasp_t && t <= p.release_t && t >= p.hold_t0;
}

ContactTrack TakeBuilder::contact() const {
  ContactTrack c(num_frames(), 2);
  for (int fi = 0; fi < c.rows(); ++fi)
    for (int s = 0; s < 2; ++s) c(fi, s) = holds(s, fi * dt_) ? 1 : 0;
  return c;
}

Motion TakeBuilder::run(int F, TakeInfo* info_out) {
  const double sp = style_.speed;
  Motion m = Motion::zeros(F);
  m.fps = static_cast<float>(fps_);
  m.betas = prof_.betas;
  m.intent = spec_.intent;
  m.object_name = spec_.object;
  m.subject = spec_.subject;
  m.gender = prof_.gender;
  m.seed = static_cast<int64_t>(seed_);
  ArmState arm_state[2];
  Rigid O_actual = O_rest_, O_prev = O_rest_;
  std::array<Rigid, 2> release_wrist;
  std::array<Mat3, 2> release_rel = {Mat3::Identity(), Mat3::Identity()};
  std::array<Mat3, 2> forearm_prev = {Mat3::Identity(), Mat3::Identity()};
  std::array<bool, 2> forearm_seen = {false, false};
  int last_driver = -1;
  double lean_f = 0, twist_f = 0, knee_f = 0;
  std::array<Vec3, 2> avoid = {Vec3::Zero(), Vec3::Zero()};
  JointFrame prev_frame;
  Mat3 free_R = Mat3::Identity();
  bool free_init = false;
  Mat3 comfort_R = Mat3::Identity();
  bool comfort_init = false;
  std::array<bool, 2> released = {false, false};
  const auto wrist_for = [](const Rigid& O, const HandGrasp& g) { return O * g.object_in_wrist.inverse(); };

  for (int fi = 0; fi < F; ++fi) {
    const double t = fi * dt_;
    // Trunk: planned leans (reach + program) with breathing, sway and noise; legs to the planted feet.
    // The posture keys are low-passed (0.15 s, a first-order lag) and looked up 0.15 s ahead,
    // so the trunk moves smoothly and still arrives with the hand.
    Trunk tr;
    const double ta = t + kTrunkLag;
    const double a = fi == 0 ? 1.0 : std::min(1.0, dt_ / kTrunkLag);
    lean_f += a * (eval_scalar(lean_, ta) + eval_scalar(prog_lean_, ta) - lean_f);
    twist_f += a * (eval_scalar(twist_, ta) + eval_scalar(prog_twist_, ta) - twist_f);
    knee_f += a * (eval_scalar(knee_, ta) + eval_scalar(prog_knee_, ta) - knee_f);
    tr.lean = lean_f + trunk_noise_(t).x() + 0.008 * std::sin(2 * M_PI * breath_f_ * t + breath_ph_);
    tr.twist = twist_f + trunk_noise_(t).y();
    tr.knee = knee_f + 0.004 * (1 + std::sin(2 * M_PI * 0.13 * t));
    tr.sway = Vec3(sway_noise_(t).x(), 0, sway_noise_(t).z());
    JointRotations L = identity_rotations();
    trunk_locals(tr, L);
    L[3] = rot_z(trunk_noise_(t).z()) * L[3];
    const Vec3 transl = pelvis_position(tr) - J(0);
    JointFrame f = forward_joints(R_.rest, R_.parents, L, transl);
    solve_legs(f, L);
    solve_head(f, t, O_prev * centre_local_, L);
    f = forward_joints(R_.rest, R_.parents, L, transl);

    // The object's planned pose.
    const double tau = t - hold_t0_;
    const bool in_hold = tau >= 0 && t <= release_t_;
    Rigid O_plan = t < hold_t0_ ? O_rest_ : O_actual;
    if (in_hold) O_plan = program_pose(tau, f, plan_[acting_].grasp.object_in_wrist);
    if (transfer_ && !plan_[1 - acting_].planned && t >= plan_[1 - acting_].reach_t0) plan_transfer(O_actual);
    // Small style noise on the carried object (none while it rests or waits for a transfer).
    const double carry = in_hold ? smooth_ramp(tau, 0.2, 0.6) * (1 - smooth_ramp(t, release_t_ - 0.6, release_t_ - 0.2)) : 0;
    if (!transfer_) O_plan.t += carry * hand_noise_(t);

    // Free segments: the object turns with the driving hand's forearm (previous frame), the
    // hand keeping its grasp pose relative to the forearm.
    if (in_hold) {
      double w = 0, pron = 0;
      free_weight(tau, &w, &pron);
      int ds = acting_;
      if (transfer_ && t > plan_[acting_].release_t && plan_[1 - acting_].planned) ds = 1 - acting_;
      if (w > 0 && forearm_seen[ds]) {
        // Low-passed (time constant ~50 ms): with the one-frame lag, the undamped loop
        // (orientation -> wrist position -> forearm -> orientation) rings at half the frame rate.
        const Mat3 Rf = forearm_prev[ds] * free_hand(ds, pron) * plan_[ds].grasp.object_in_wrist.R;
        free_R = free_init ? slerp_matrix(free_R, Rf, std::min(1.0, dt_ / 0.05)) : Rf;
        free_init = true;
        const Vec3 c = O_plan * centre_local_;
        O_plan.R = slerp_matrix(O_plan.R, free_R, w);
        O_plan.t = c - O_plan.R * centre_local_;
      } else {
        free_init = false;
      }
    }
    // Comfort: where the planned orientation would bend the driving wrist beyond its range
    // (by the previous frame's forearm), turn the object about its centre until the wrist is
    // back inside (with a margin). Faded in after the lift-off and out before the put-down,
    // where the object must sit flat on the table.
    if (in_hold && !transfer_) {
      const double fade = smooth_ramp(tau, 0.0, 0.12) * (1 - smooth_ramp(t, release_t_ - 0.5, release_t_ - 0.1));
      if (fade > 0 && forearm_seen[acting_]) {
        // The world rotation that brings hand s's wrist (and forearm twist) back in range.
        const auto correction = [&](int hs, const Mat3& Ro) {
          const HandRig& h = hand(hs);
          const Mat3 WR = Ro * plan_[hs].grasp.object_in_wrist.R.transpose();
          const Mat3 Lw = forearm_prev[hs].transpose() * WR;
          Quat sw, tw;
          swing_twist(Quat(Lw).conjugate(), h.arm.d2, &sw, &tw);  // Lw = T S
          const Mat3 S = sw.conjugate().toRotationMatrix(), T = tw.conjugate().toRotationMatrix();
          const Mat3 L2 = project_to_limits(h.elbow, T, 0.15) * project_to_limits(h.wrist, S, 0.12);
          return Mat3(forearm_prev[hs] * L2 * Lw.transpose() * forearm_prev[hs].transpose());
        };
        Mat3 C = correction(acting_, O_plan.R);
        // A second holding hand: corrected after the first, the two halves shared.
        if (two_hand_ && forearm_seen[1 - acting_]) C = slerp_matrix(C, correction(1 - acting_, C * O_plan.R) * C, 0.5);
        const Mat3 Rc = slerp_matrix(Mat3::Identity(), C, fade);
        comfort_R = comfort_init ? slerp_matrix(comfort_R, Rc, std::min(1.0, dt_ / 0.05)) : Rc;
        comfort_init = true;
        const Vec3 c = O_plan * centre_local_;
        O_plan.R = comfort_R * O_plan.R;
        O_plan.t = c - O_plan.R * centre_local_;
      }
    }
    // Which hand drives the object: the first holding one.
    int driver = -1;
    for (int s : {acting_, 1 - acting_}) {
      const HandPlan& p = plan_[s];
      if (driver < 0 && p.active && p.planned && t >= p.hold_t0 && t <= p.release_t) driver = s;
    }
    if (driver >= 0 && driver != last_driver && forearm_seen[driver]) {
      // A hand takes over: its pose relative to its forearm is what it has now, so that free
      // segments carry on from the object's actual orientation without a jump.
      const Rigid W = O_actual * plan_[driver].grasp.object_in_wrist.inverse();
      hand_in_forearm_[driver] = forearm_prev[driver].transpose() * W.R;
      free_R = O_actual.R;
      if (in_hold) {
        double w = 0, pron = 0;
        free_weight(tau, &w, &pron);
        hand_in_forearm_[driver] = axis_rotation(hand(driver).arm.d2, -hand(driver).sigma * pron) * hand_in_forearm_[driver];
        if (w > 0) {
          const Vec3 c = O_plan * centre_local_;
          O_plan.R = slerp_matrix(O_plan.R, O_actual.R, w);
          O_plan.t = c - O_plan.R * centre_local_;
        }
      }
    }
    last_driver = driver;
    std::array<bool, 2> holding = {false, false};
    const int first = driver >= 0 ? driver : acting_;
    for (int pass = 0; pass < 2; ++pass) {
      const int s = pass == 0 ? first : 1 - first;
      const HandRig& h = hand(s);
      const HandPlan& p = plan_[s];
      // The object this hand answers to: the plan for the driver, the driven pose for the other.
      const Rigid O_now = (pass == 1 && driver >= 0) ? O_actual : (driver >= 0 ? O_plan : O_actual);
      double rest_swivel = 0;
      const Rigid rest = rest_wrist(f, s, &rest_swivel);
      // At rest and while moving freely the hand keeps a comfortable pose relative to the
      // forearm; it turns to the world-fixed grasp orientation only on the final approach.
      ArmTarget target;
      target.p = rest.t;
      target.w_abs = 0;
      target.exact = false;
      target.pref_swivel = rest_swivel;
      target.w_pref = 1;
      double open_w = 0, close_w = 0;
      if (p.active && p.planned) {
        const HandGrasp& g = p.grasp;
        if (t < p.grasp_t) {
          // Reach: rest -> lifted via -> pre-grasp (backed off along the palm normal) -> grasp.
          // One bell-shaped movement (as measured on the CMU reaches) on a minimum-jerk clock,
          // along a cubic Bezier: up from rest over the table edge, in along the palm normal
          // from the pre-grasp point.
          const Vec3 n = g.wrist.R * h.frame0.col(2);
          const Vec3 pre = g.wrist.t - n * 0.08 + Vec3(0, 0.04, 0);
          const double T = p.grasp_t - p.reach_t0;
          // (Taking the object from the other hand in the air there is no table edge to clear.)
          const bool from_table = !(transfer_ && s != acting_);
          const Vec3 lift = from_table ? Vec3(rest.t + Vec3(0, std::max(0.12, pre.y() + 0.08 - rest.t.y()), 0.3 * (pre.z() - rest.t.z())))
                                       : Vec3(rest.t + 0.35 * (pre - rest.t) - 0.05 * n);
          const double u = min_jerk((t - p.reach_t0) / T), v = 1 - u;
          target.p = v * v * v * rest.t + 3 * v * v * u * lift + 3 * v * u * u * pre + u * u * u * g.wrist.t;
          target.L_rel = slerp_matrix(Mat3::Identity(), hand_in_forearm_[s], smooth_ramp(t, p.reach_t0 + 0.1 * T, p.reach_t0 + 0.7 * T));
          target.R = g.wrist.R;
          // The hand has its grasp orientation at the pre-grasp point, then moves straight in.
          target.w_abs = smooth_ramp(t, p.reach_t0 + 0.5 * T, p.reach_t0 + 0.78 * T);
          target.exact = false;  // projected into range on the way; the grasp itself is comfortable
          target.w_pref = 1 - smooth_ramp(t, p.reach_t0, p.reach_t0 + 0.4 * T);
          open_w = smooth_ramp(t, p.reach_t0 + 0.2 * T, p.reach_t0 + 0.75 * T);
        } else if (t <= p.release_t) {
          holding[s] = holds(s, t);
          target = ArmTarget(wrist_for(O_now, g));
          target.w_pref = 0;
          open_w = 1;
          close_w = smooth_ramp(t, p.grasp_t, p.grasp_t + close_d_);
          release_wrist[s] = wrist_for(O_now, g);
        } else {
          // Release: open the fingers, back off along the palm normal, return to rest.
          released[s] = true;
          const Rigid& G = release_wrist[s];
          const Vec3 n = G.R * h.frame0.col(2);
          // The hand backs off once the fingers are mostly open (they would drag through the object).
          const double t0 = p.release_t + 0.34 / sp, T = retreat_d_;
          // Back off along the palm normal (and up, toward the body), the way the hand came in,
          // keeping the grasp orientation until clear of the object; then down to rest.
          const Vec3 off = G.t - n * 0.12 + Vec3(0, 0.07, -0.03);
          target.p = eval_track({{t0, G.t, Quat::Identity(), false},
                                 {t0 + 0.4 * T, off, Quat::Identity(), true},
                                 {t0 + T, rest.t, Quat::Identity(), false}},
                                t).t;
          target.R = G.R;
          target.w_abs = 1 - smooth_ramp(t, t0 + 0.4 * T, t0 + 0.75 * T);
          target.exact = false;
          target.w_pref = smooth_ramp(t, t0 + 0.6 * T, t0 + T);
          target.L_rel = slerp_matrix(release_rel[s], Mat3::Identity(), smooth_ramp(t, t0 + 0.4 * T, t0 + T));
          close_w = 1 - smooth_ramp(t, p.release_t, p.release_t + 0.3 / sp);
          open_w = 1 - smooth_ramp(t, t0 + 0.3 * T, t0 + T);
        }
      } else if (prog_.other == OtherHand::kAssist && s != acting_ && !prog_.assist.empty()) {
        const Rigid a = assist_target(s, t, rest, O_now);
        const double a0 = hold_t0_ + prog_.assist.front().t, a1 = hold_t0_ + prog_.assist.back().t;
        target.p = a.t;
        target.R = a.R;
        target.w_abs = smooth_ramp(t, a0 - 0.6 / sp, a0 - 0.05) * (1 - smooth_ramp(t, a1 + 0.05, a1 + 0.7 / sp));
        target.exact = false;
        target.w_pref = 1 - target.w_abs;
      }
      // Avoidance: a hand that neither holds the object nor is closing in on it keeps its
      // joints 3.5 cm clear of the object's surface (last frame's joints; the push is
      // low-passed), so no finger sweeps through it on the way in or out.
      {
        const bool closing = p.active && p.planned && t >= p.reach_t0 + 0.7 * (p.grasp_t - p.reach_t0) && t <= p.release_t + 0.34 / sp;
        Vec3 push = Vec3::Zero();
        if (!closing && fi > 0) {
          const Rigid inv = O_actual.inverse();
          const int f0 = s == 0 ? 25 : 40;
          double worst = 0;
          Vec3 dir = Vec3::Zero();
          // The wrist, the 15 finger joints and the 5 fingertips (extrapolated past the last joint).
          std::vector<Vec3> pts = {prev_frame.p[h.wrist]};
          for (int j = 0; j < 15; ++j) pts.push_back(prev_frame.p[f0 + j]);
          for (const FingerRig& fr : h.fingers) pts.push_back(2 * prev_frame.p[fr.joints[2]] - prev_frame.p[fr.joints[1]]);
          for (const Vec3& w : pts) {
            const Vec3 x = inv * w;
            if (geo_->box.exteriorDistance(x) > 0.07) continue;
            Vec3 c;
            const double d = geo_->query->distance(x, &c) * (geo_->query->signed_distance(x) < 0 ? -1 : 1);
            if (0.045 - d > worst) worst = 0.045 - d, dir = O_actual.R * (x - c).normalized() * (d < 0 ? -1 : 1);
          }
          push = worst * dir;
        }
        avoid[s] += std::min(1.0, dt_ / 0.03) * (push * 2.0 - avoid[s]);
        target.p += avoid[s];
      }
      const ArmSolve a = solve_arm(R_, h, f, target, arm_state[s], dt_);
      forearm_prev[s] = a.forearm;
      forearm_seen[s] = true;
      if (holding[s] || (p.active && p.planned && t >= p.grasp_t && t <= p.release_t))
        release_rel[s] = a.forearm.transpose() * target.orientation(a.forearm);
      L[h.collar] = a.collar;
      L[h.shoulder] = a.shoulder;
      L[h.elbow] = a.elbow;
      L[h.wrist] = a.wrist;
      FingerPose fp = relaxed_[s];
      if (p.active && p.planned) fp = blend_fingers(blend_fingers(fp, p.grasp.open, open_w), p.grasp.closed, close_w);
      const int f0 = s == 0 ? 25 : 40;
      for (int i = 0; i < 15; ++i) L[f0 + i] = fp[i];
      if (pass == 0 && driver >= 0) {
        // The object follows the driving wrist exactly as it will be stored (float axis-angles).
        JointRotations Lr = L;
        for (int j = 0; j < kNumJoints; ++j) {
          const Eigen::AngleAxisd aa(L[j]);
          const Eigen::Vector3f v = (aa.axis() * aa.angle()).cast<float>();
          Lr[j] = math::matrix_from_axis_angle<double>(v.cast<double>());
        }
        const JointFrame fr = forward_joints(R_.rest, R_.parents, Lr, transl.cast<float>().cast<double>());
        O_actual = Rigid{fr.R[h.wrist], fr.p[h.wrist]} * p.grasp.object_in_wrist;
      }
    }
    if (driver < 0 && t < hold_t0_) O_actual = O_rest_;  // after the release it stays where it was left

    for (int j = 0; j < kNumJoints; ++j) {
      const Eigen::AngleAxisd aa(L[j]);
      const Vec3 v = aa.axis() * aa.angle();
      for (int c = 0; c < 3; ++c) m.poses(fi, 3 * j + c) = static_cast<float>(v(c));
    }
    m.transl.row(fi) = transl.cast<float>().transpose();
    prev_frame = forward_joints(R_.rest, R_.parents, L, transl);
    for (int k = 0; k < 9; ++k) m.object_rotation(fi, k) = static_cast<float>(O_actual.R(k / 3, k % 3));
    m.object_translation.row(fi) = O_actual.t.cast<float>().transpose();
    for (int s = 0; s < 2; ++s) m.contact(fi, s) = holding[s] ? 1 : 0;
    O_prev = O_actual;
  }
  if (info_out) {
    TakeInfo info;
    info.hand = two_hand_ ? "both" : (acting_ == 0 ? "left" : "right");
    info.grasp_clearance = plan_[acting_].grasp.clearance;
    info.table_height = th_;
    info.reach_frame = static_cast<int>(reach_t0_ * fps_);
    info.grasp_frame = static_cast<int>(hold_t0_ * fps_);
    info.release_frame = static_cast<int>(release_t_ * fps_);
    *info_out = info;
  }
  return m;
}

}  // namespace

// ---- public helpers ---------------------------------------------------------------------------

const std::vector<std::string>& subject_ids() {
  static const std::vector<std::string> ids = [] {
    std::vector<std::string> v;
    for (const SubjectRow& s : kSubjects) v.push_back(s.id);
    return v;
  }();
  return ids;
}

SubjectProfile subject_profile(const std::string& id) {
  for (const SubjectRow& s : kSubjects) {
    if (id != s.id) continue;
    SubjectProfile p;
    p.id = s.id;
    p.gender = s.gender;
    p.left_hand_rate = s.left;
    p.speed = s.speed;
    p.amplitude = s.amplitude;
    std::mt19937_64 rng(splitmix(fnv1a("imos-subject-" + id)));
    std::normal_distribution<double> N(0, 1);
    p.betas = Eigen::VectorXf::Zero(kNumBetas);
    const double sd[kNumBetas] = {0.9, 0.8, 0.6, 0.5, 0.4, 0.4, 0.3, 0.3, 0.3, 0.3};
    for (int i = 0; i < kNumBetas; ++i) p.betas(i) = static_cast<float>(std::clamp(sd[i] * N(rng), -2.0, 2.0));
    return p;
  }
  std::string known;
  for (const auto& k : subject_ids()) known += (known.empty() ? "" : ", ") + k;
  throw std::invalid_argument("unknown subject '" + id + "' (known: " + known + ")");
}

std::string split_of(const std::string& subject) {
  if (subject == "s1") return "val";
  if (subject == "s10") return "test";
  return "train";
}

std::string sequence_name(const TakeSpec& s) {
  return s.subject + "_" + s.object + "_" + s.intent + "_" + std::to_string(s.take);
}

uint64_t take_seed(const TakeSpec& s) {
  return splitmix(fnv1a(std::to_string(s.seed) + "|" + sequence_name(s))) & 0x7fffffffffffffffull;
}

// ---- Choreographer ---------------------------------------------------------------------------

Choreographer::Choreographer(const body::BodyModel& model, const ChoreographerOptions& options)
    : model_(&model), options_(options) {}

const BodyRig& Choreographer::rig_for_betas(const Eigen::VectorXf& betas) const {
  std::string key = "betas:";
  for (Eigen::Index i = 0; i < betas.size(); ++i) key += std::to_string(betas(i)) + ",";
  std::lock_guard<std::mutex> lock(mutex_);
  auto& slot = rigs_[key];
  if (!slot) slot = std::make_unique<BodyRig>(make_body_rig(*model_, betas));
  return *slot;
}

const BodyRig& Choreographer::rig(const std::string& subject) const {
  const SubjectProfile p = subject_profile(subject);
  std::lock_guard<std::mutex> lock(mutex_);
  auto& slot = rigs_[subject];
  if (!slot) slot = std::make_unique<BodyRig>(make_body_rig(*model_, p.betas));
  return *slot;
}

std::shared_ptr<const ObjectGeometry> Choreographer::object(const std::string& name) const {
  objects::find_object(name);  // throws for an unknown object, before taking the lock
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = objects_.find(name);
    if (it != objects_.end()) return it->second;
  }
  auto g = load_object_geometry(name);
  std::lock_guard<std::mutex> lock(mutex_);
  return objects_.emplace(name, g).first->second;
}

Motion Choreographer::make(const TakeSpec& spec, TakeInfo* info) const {
  return make(spec, [](const ContactTrack& contact) { return static_cast<int>(contact.rows()); }, info);
}

Motion Choreographer::make(const TakeSpec& spec, const FramesToSolve& frames_to_solve, TakeInfo* info) const {
  objects::intent_index(spec.intent);  // throws with the list for an unknown intent
  TakeBuilder take(*this, spec);
  return take.run(std::clamp(frames_to_solve(take.contact()), 0, take.num_frames()), info);
}

}  // namespace imos::data
