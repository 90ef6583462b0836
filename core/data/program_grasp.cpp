#include "data/program_grasp.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "objects/object_mesh.h"

namespace imos::data {

namespace {

int first_finger(const HandRig& h) { return h.side == body::Side::kLeft ? 25 : 40; }

// Poses the hand's vertices hand-locally: the wrist at a given world pose, the fingers by their
// local rotations, every other joint rigidly following the wrist.
class HandPoser {
 public:
  HandPoser(const BodyRig& rig, const HandRig& hand) : rig_(rig), hand_(hand), first_(first_finger(hand)) {}

  void set_wrist(const Mat3& R, const Vec3& p) {
    Gw_ = R;
    pw_ = p;
    Aw_.leftCols<3>() = R;
    Aw_.col(3) = p - R * J(hand_.wrist);
    if (posed_) for (int i = 0; i < 15; ++i) update_joint(i);  // parents before children
  }
  void set_fingers(const FingerPose& f) {
    local_ = f;
    posed_ = true;
    for (int i = 0; i < 15; ++i) update_joint(i);
  }
  // Changes one finger joint and re-poses its descendants.
  void set_joint(int finger, int k, const Mat3& R) {
    const FingerRig& fr = hand_.fingers[finger];
    local_[fr.joints[k] - first_] = R;
    for (int kk = k; kk < 3; ++kk) update_joint(fr.joints[kk] - first_);
  }
  const FingerPose& fingers() const { return local_; }
  Vec3 vertex(int i) const {
    Eigen::Matrix<double, 3, 4> M = Eigen::Matrix<double, 3, 4>::Zero();
    for (const auto& [j, w] : hand_.verts.weights[i]) {
      const int k = j - first_;
      M += double(w) * (k >= 0 && k < 15 ? A_[k] : Aw_);
    }
    return M.leftCols<3>() * hand_.verts.rest.row(i).transpose().cast<double>() + M.col(3);
  }

 private:
  Vec3 J(int j) const { return rig_.rest.row(j).transpose().cast<double>(); }
  void update_joint(int i) {
    const int j = first_ + i, parent = rig_.parents[j];
    const bool wrist_parent = parent == hand_.wrist;
    const Mat3& Gp = wrist_parent ? Gw_ : G_[parent - first_];
    const Vec3& pp = wrist_parent ? pw_ : p_[parent - first_];
    G_[i] = Gp * local_[i];
    p_[i] = Gp * (J(j) - J(parent)) + pp;
    A_[i].leftCols<3>() = G_[i];
    A_[i].col(3) = p_[i] - G_[i] * J(j);
  }

  const BodyRig& rig_;
  const HandRig& hand_;
  int first_;
  bool posed_ = false;
  Mat3 Gw_ = Mat3::Identity();
  Vec3 pw_ = Vec3::Zero();
  Eigen::Matrix<double, 3, 4> Aw_;
  FingerPose local_;
  std::array<Mat3, 15> G_;
  std::array<Vec3, 15> p_;
  std::array<Eigen::Matrix<double, 3, 4>, 15> A_;
};

// Lower bounds stand in for measurements where they prove what a measurement would decide.
// kSlack (1 nm) absorbs double rounding, so a skipped measurement never changes a decision (the
// planner resolves 0.2 mm).
constexpr double kSlack = 1e-9;

// Signed distance of world points to the posed object, culled by the bounding box: `far` for
// a point more than `far` outside it (at least that far from the surface).
class ObjectDistance {
 public:
  ObjectDistance(const ObjectGeometry& o, const Rigid& pose, double far)
      : o_(o), inv_(pose.inverse()), box_(o.box.min() - Vec3::Constant(far), o.box.max() + Vec3::Constant(far)), far_(far) {}
  double operator()(const Vec3& world) const {
    const Vec3 x = inv_ * world;
    if (!box_.contains(x)) return far_;
    return o_.query->signed_distance(x);
  }
  /// A lower bound of operator() without a query: a point outside the mesh's box is outside a
  /// closed mesh, at least its distance to the box from the surface. -inf inside the box (it
  /// may be inside the object) and for an open mesh.
  double lower_bound(const Vec3& world) const {
    const double outside = o_.box.exteriorDistance(inv_ * world);
    if (!(outside > 0) || !o_.query->closed()) return -std::numeric_limits<double>::infinity();
    return std::min(outside, far_) - kSlack;
  }
  double far() const { return far_; }

 private:
  const ObjectGeometry& o_;
  Rigid inv_;
  Eigen::AlignedBox3d box_;
  double far_;
};

// Per hand vertex: where its signed distance was last measured, and the value. The signed
// distance is 1-Lipschitz, so a vertex that has moved by r since would measure at least d - r
// now, or `far` if it has left the culling box (`bound`).
struct DistanceCache {
  std::vector<Vec3> x;
  std::vector<double> d;
  double far;
  DistanceCache(int n, double far) : x(n, Vec3::Zero()), d(n, std::numeric_limits<double>::quiet_NaN()), far(far) {}
  double bound(int i, const Vec3& v) const {
    if (std::isnan(d[i])) return -std::numeric_limits<double>::infinity();
    return std::min(d[i] - (v - x[i]).norm(), far) - kSlack;
  }
};

// The best lower bound of what hand vertex i would measure at v, without measuring it.
double lower_bound(const ObjectDistance& dist, const DistanceCache* cache, int i, const Vec3& v) {
  return std::max(cache ? cache->bound(i, v) : -std::numeric_limits<double>::infinity(), dist.lower_bound(v));
}

// Min signed distance over some hand vertices (a lower bound where the bounds prove it is at
// least `stop`), stopping early below `stop`; `which` gets the vertex that went below.
double min_distance(const HandPoser& hp, const ObjectDistance& dist, const std::vector<int>& idx, double stop,
                    DistanceCache* cache, int* which = nullptr) {
  double m = std::numeric_limits<double>::infinity();
  for (int i : idx) {
    const Vec3 v = hp.vertex(i);
    const double lower = lower_bound(dist, cache, i, v);
    if (lower >= stop) {
      m = std::min(m, lower);
      continue;
    }
    const double d = dist(v);
    if (cache) cache->x[i] = v, cache->d[i] = d;
    if (d < m && which) *which = i;
    m = std::min(m, d);
    if (m < stop) break;
  }
  return m;
}

// The exact min signed distance over some hand vertices. They are measured from the lowest
// bound up, and the rest are skipped once a bound reaches the min so far: no vertex at least
// that far away can lower it.
double exact_min_distance(const HandPoser& hp, const ObjectDistance& dist, const std::vector<int>& idx,
                          DistanceCache* cache) {
  std::vector<std::pair<double, int>> by_bound;  // (bound, position in idx)
  std::vector<Vec3> v(idx.size());
  for (size_t k = 0; k < idx.size(); ++k) {
    v[k] = hp.vertex(idx[k]);
    by_bound.push_back({lower_bound(dist, cache, idx[k], v[k]), static_cast<int>(k)});
  }
  std::sort(by_bound.begin(), by_bound.end());
  double m = std::numeric_limits<double>::infinity();
  for (const auto& [lower, k] : by_bound) {
    if (lower >= m) break;
    const double d = dist(v[k]);
    if (cache) cache->x[idx[k]] = v[k], cache->d[idx[k]] = d;
    m = std::min(m, d);
  }
  return m;
}

}  // namespace

std::shared_ptr<const ObjectGeometry> load_object_geometry(const std::string& name) {
  auto g = std::make_shared<ObjectGeometry>();
  g->info = &objects::find_object(name);
  g->mesh = objects::object_mesh(name);
  g->query = std::make_shared<io::MeshQuery>(g->mesh);
  const Eigen::Vector3f lo = g->mesh.V.colwise().minCoeff(), hi = g->mesh.V.colwise().maxCoeff();
  g->box = Eigen::AlignedBox3d(lo.cast<double>(), hi.cast<double>());
  return g;
}

Mat3 wrist_rotation_for_frame(const HandRig& hand, const Mat3& frame) { return frame * hand.frame0.transpose(); }

Mat3 hand_frame(const HandRig& hand, const Vec3& palm_normal, const Vec3& finger_pref) {
  const Vec3 n = palm_normal.normalized();
  Vec3 a = finger_pref - finger_pref.dot(n) * n;
  if (a.norm() < 1e-6) {
    a = Vec3::UnitY().cross(n);
    if (a.norm() < 1e-6) a = Vec3::UnitZ();
  }
  a.normalize();
  const Vec3 t = hand.side == body::Side::kLeft ? n.cross(a) : a.cross(n);
  Mat3 F;
  F << a, t, n;
  return F;
}

FingerPose relaxed_fingers(const HandRig& hand, double curl) {
  FingerPose p;
  p.fill(Mat3::Identity());
  const int first = first_finger(hand);
  // Thumb, index, middle, ring, pinky: the ulnar fingers curl more at rest.
  const double base[5] = {0.10, 0.20, 0.28, 0.34, 0.40};
  for (int f = 0; f < 5; ++f) {
    const FingerRig& fr = hand.fingers[f];
    for (int k = 0; k < 3; ++k) {
      double a = curl * base[f] * (k == 0 ? 0.8 : k == 1 ? 1.2 : 0.7);
      Mat3 R = axis_rotation(fr.axis[k], a);
      if (fr.thumb && k == 0) R = axis_rotation(hand.thumb_opposition_axis, 0.25 * curl) * R;
      p[fr.joints[k] - first] = R;
    }
  }
  return p;
}

FingerPose blend_fingers(const FingerPose& a, const FingerPose& b, double t) {
  FingerPose o;
  for (int i = 0; i < 15; ++i) o[i] = slerp_matrix(a[i], b[i], t);
  return o;
}

Rigid place_hand(const BodyRig& rig, body::Side side, const ObjectGeometry& object, const Rigid& object_pose,
                 const GraspSpec& spec) {
  const HandRig& hand = rig.hand(side);
  // 1. Hand frame and wrist rotation.
  const Vec3 n = spec.approach.normalized();
  const Mat3 frame = hand_frame(hand, n, spec.finger_pref);
  const Mat3 R = wrist_rotation_for_frame(hand, frame);
  // 2. Palm point on the surface along the approach ray.
  Vec3 surface = spec.aim;
  const Rigid inv = object_pose.inverse();
  const double s = object.query->ray_hit(inv * (spec.aim - n * 1.0), inv.R * n);
  if (s >= 0) {
    surface = spec.aim - n * 1.0 + n * s;
  } else {
    Vec3 c;
    object.query->distance(object_pose.inverse() * spec.aim, &c);
    surface = object_pose * c;
  }
  return {R, surface - n * spec.palm_gap - R * (hand.palm0 - hand.wrist0)};
}

HandGrasp plan_grasp(const BodyRig& rig, body::Side side, const ObjectGeometry& object, const Rigid& object_pose,
                 const GraspSpec& spec) {
  const HandRig& hand = rig.hand(side);
  const int first = first_finger(hand);
  HandGrasp g;
  const Vec3 n = spec.approach.normalized();
  const Rigid placed = place_hand(rig, side, object, object_pose, spec);
  const Mat3 R = placed.R;
  Vec3 wrist = placed.t;

  // The open hand: fingers barely flexed, the thumb abducted out of the palm's way.
  FingerPose open;
  open.fill(Mat3::Identity());
  for (const FingerRig& fr : hand.fingers)
    for (int k = 0; k < 3; ++k) open[fr.joints[k] - first] = axis_rotation(fr.axis[k], fr.thumb ? 0.0 : spec.open_flex);
  const FingerRig& thumb = hand.fingers[0];
  open[thumb.joints[0] - first] = axis_rotation(hand.thumb_opposition_axis, -0.8);
  HandPoser hp(rig, hand);
  hp.set_fingers(open);
  const ObjectDistance dist(object, object_pose, 0.05);
  std::vector<int> all(hand.verts.size());
  for (int i = 0; i < hand.verts.size(); ++i) all[i] = i;
  DistanceCache cache(hand.verts.size(), dist.far());
  // The cached bound needs a closed mesh (a 1-Lipschitz signed distance): on an open user mesh
  // the push-out and the final clearance measure every vertex, as the fingers always did.
  DistanceCache* const closed_cache = object.query->closed() ? &cache : nullptr;
  // Push the open hand back along -n, just far enough for it to clear the surface (bisection
  // on the offset; at most 8 cm). The vertex that stopped the last test is tested first: a hand
  // still in the object usually fails on it again.
  std::vector<int> order = all;
  const auto clear_at = [&](double off) {
    hp.set_wrist(R, wrist - n * off);
    int hit = -1;
    if (min_distance(hp, dist, order, spec.clearance, closed_cache, &hit) >= spec.clearance) return true;
    const auto at = std::find(order.begin(), order.end(), hit);
    std::rotate(order.begin(), at, at + 1);
    return false;
  };
  if (!clear_at(0)) {
    double lo = 0, hi = 0.01;
    while (hi < 0.08 && !clear_at(hi)) lo = hi, hi *= 2;
    for (int it = 0; it < 10; ++it) {
      const double mid = 0.5 * (lo + hi);
      (clear_at(mid) ? hi : lo) = mid;
    }
    wrist -= n * hi;
  }
  hp.set_wrist(R, wrist);
  g.open = open;

  // 3. Thumb opposition, backed off if it would enter the object.
  {
    const auto try_opp = [&](double a) {
      hp.set_joint(0, 0, axis_rotation(hand.thumb_opposition_axis, a));
      return min_distance(hp, dist, thumb.moving[0], spec.clearance, &cache) >= spec.clearance;
    };
    double lo = -0.8, hi = spec.opposition;
    if (!try_opp(hi)) {
      for (int it = 0; it < 10; ++it) {
        const double mid = 0.5 * (lo + hi);
        (try_opp(mid) ? lo : hi) = mid;
      }
      try_opp(lo);
    }
  }
  g.open[thumb.joints[0] - first] = hp.fingers()[thumb.joints[0] - first];

  // Close every finger: its three joints curl together (in the ratio of a natural curl); when
  // a segment touches, it and the joints before it stop and the joints after it curl on, so
  // the finger wraps the surface (GraspIt's auto-grasp).
  const double ratio[3] = {1.0, 1.1, 0.8};
  for (int f = 0; f < 5; ++f) {
    const FingerRig& fr = hand.fingers[f];
    std::array<Mat3, 3> base;
    for (int k = 0; k < 3; ++k) base[k] = hp.fingers()[fr.joints[k] - first];
    std::array<double, 3> angle = {0, 0, 0};
    int active = 0;  // joints active..2 still curl
    const auto pose = [&](const std::array<double, 3>& a) {
      for (int k = active; k < 3; ++k) hp.set_joint(f, k, Mat3(axis_rotation(fr.axis[k], a[k]) * base[k]));
    };
    const auto advanced = [&](double t) {
      std::array<double, 3> a = angle;
      for (int k = active; k < 3; ++k) a[k] = std::min(fr.max_flex[k], angle[k] + t * ratio[k]);
      return a;
    };
    while (active < 3) {
      bool moving = false;
      for (int k = active; k < 3; ++k) moving |= angle[k] < fr.max_flex[k] - 1e-9;
      if (!moving) break;
      // Step until something touches, then bisect the step.
      const double step = 0.08;
      int hit = -1;
      double lo = 0, hi = 0;
      for (double t = step; t < 3.0; t += step) {
        pose(advanced(t));
        int w = -1;
        if (min_distance(hp, dist, fr.moving[active], spec.clearance, &cache, &w) < spec.clearance) {
          hit = w;
          hi = t;
          break;
        }
        lo = t;
        bool more = false;
        for (int k = active; k < 3; ++k) more |= advanced(t)[k] < fr.max_flex[k] - 1e-9;
        if (!more) break;
      }
      if (hit < 0) {
        angle = advanced(lo);
        pose(angle);
        break;
      }
      for (int it = 0; it < 6; ++it) {
        const double mid = 0.5 * (lo + hi);
        pose(advanced(mid));
        int w = -1;
        if (min_distance(hp, dist, fr.moving[active], spec.clearance, &cache, &w) < spec.clearance) hi = mid, hit = w;
        else lo = mid;
      }
      angle = advanced(lo);
      pose(angle);
      ++g.touching;
      // The touching segment and those before it stop.
      int seg = 2;
      for (int k = 0; k < 3; ++k)
        if (hand.dominant[hit] == fr.joints[k]) seg = k;
      active = std::max(active, seg + 1);
    }
  }
  g.closed = hp.fingers();
  g.clearance = exact_min_distance(hp, dist, all, closed_cache);
  g.wrist = {R, wrist};
  g.object_in_wrist = g.wrist.inverse() * object_pose;
  return g;
}

}  // namespace imos::data
