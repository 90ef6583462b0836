#include "data/program.h"

#include <algorithm>
#include <cmath>

namespace imos::data {

namespace {

using objects::Grasp;
using objects::ObjectInfo;

// Builds a program key by key on a running clock.
class Builder {
 public:
  Builder(const std::string& intent, const ObjectInfo& obj, const Style& st) : obj_(obj), st_(st) {
    p_.intent = intent;
    ObjectKey k;  // the resting pose, at t = 0
    p_.keys.push_back(k);
    p_.head.push_back({0, Look::kObject, Vec3::Zero()});
    p_.posture.push_back({0, 0, 0, 0});
  }
  double u(double a, double b) { return std::uniform_real_distribution<double>(a, b)(*st_.rng); }
  int ui(int a, int b) { return std::uniform_int_distribution<int>(a, b)(*st_.rng); }
  bool chance(double p) { return u(0, 1) < p; }
  // Seconds scaled by the take's speed (and a little jitter).
  double dur(double s) { return s / st_.speed * u(0.9, 1.1); }
  double amp(double a) { return a * st_.amplitude; }
  int reps(int lo, int hi) {
    return std::max(1, static_cast<int>(std::lround(ui(lo, hi) * st_.repeats)));
  }
  double now() const { return t_; }
  const ObjectInfo& obj() const { return obj_; }

  // Lifts the object off the table.
  void lift_off() { key(dur(0.35), Anchor::kRest, Vec3(0, 0.07, -0.02), Vec3::Zero(), Align::kCentre, true); }
  ObjectKey& key(double dt, Anchor a, const Vec3& off, const Vec3& tilt = Vec3::Zero(), Align al = Align::kCentre,
                 bool via = false) {
    t_ += dt;
    ObjectKey k;
    k.t = t_;
    k.anchor = a;
    k.offset = off;
    k.tilt = tilt;
    k.align = al;
    k.via = via;
    p_.keys.push_back(k);
    return p_.keys.back();
  }
  // Marks the last key's orientation as free (see ObjectKey::free); not for two-handed objects,
  // whose second hand could not follow the first one's forearm.
  void free_last() {
    if (obj_.hands < 2 || p_.intent == "offhand") p_.keys.back().free = true;
  }
  // Holds the last key for dt seconds.
  void hold(double dt) {
    ObjectKey k = p_.keys.back();
    t_ += dt;
    k.t = t_;
    k.via = false;
    p_.keys.push_back(k);
  }
  void osc(double t0, double t1, double freq, const Vec3& tr, const Vec3& rot, bool rectified = false,
           double phase = 0) {
    Oscillation o;
    o.t0 = t0;
    o.t1 = t1;
    o.freq = freq;
    o.translate = tr * st_.amplitude;
    o.rotate = rot * st_.amplitude;
    o.rectified = rectified;
    o.phase = phase;
    p_.oscillations.push_back(o);
  }
  void head(double t, Look l, const Vec3& posture = Vec3::Zero()) { p_.head.push_back({t, l, posture}); }
  void posture(double t, double lean, double twist = 0, double knee = 0) { p_.posture.push_back({t, lean, twist, knee}); }
  void assist(double t, const Vec3& off, const Vec3& palm, const Vec3& fingers, bool via = false) {
    p_.assist.push_back({t, off, palm, fingers, via});
  }
  // Brings the object back to the table (near where it was) and ends the program.
  Program finish(bool back = true) {
    if (back) {
      const Vec3 place(u(-0.04, 0.04), 0, u(-0.03, 0.03));
      key(dur(0.7), Anchor::kRest, place + Vec3(0, 0.07, -0.01), Vec3::Zero(), Align::kCentre, true);
      key(dur(0.45), Anchor::kRest, place);
    }
    p_.duration = t_;
    p_.put_back = back;
    // The trunk and head settle back as the object returns.
    head(t_ - (back ? dur(0.6) : 0.0), Look::kObject);
    posture(t_, 0);
    std::stable_sort(p_.head.begin(), p_.head.end(), [](const HeadKey& a, const HeadKey& b) { return a.t < b.t; });
    std::stable_sort(p_.posture.begin(), p_.posture.end(), [](const PostureKey& a, const PostureKey& b) { return a.t < b.t; });
    return p_;
  }
  Program& program() { return p_; }

 private:
  const ObjectInfo& obj_;
  Style st_;
  Program p_;
  double t_ = 0;
};

bool elongated(const ObjectInfo& o) { return o.size.x() > 1.8 * std::max(o.size.y(), o.size.z()); }

// "In front of the chest" for the object, a little toward the acting side.
Vec3 front(Builder& b, double dy = -0.08, double dz = 0.30) {
  return Vec3(b.u(0.02, 0.08), dy + b.u(-0.03, 0.03), dz + b.u(-0.03, 0.03));
}

// --- the intents ----------------------------------------------------------------------------

Program offhand(Builder& b) {
  b.lift_off();
  // The transfer point: in front of the body, near the midline.
  const Vec3 tr(b.u(-0.06, 0.0), b.u(-0.16, -0.06), b.u(0.26, 0.34));
  b.key(b.dur(0.8), Anchor::kBody, tr);
  b.free_last();
  const double arrive = b.now();
  b.hold(b.dur(1.8));  // the other hand reaches and grasps, the first lets go and backs off
  Program& p = b.program();
  p.other = OtherHand::kTransfer;
  p.transfer_arrive = arrive;
  p.transfer_grasp = arrive + 0.5 * (b.now() - arrive);
  p.transfer_release = arrive + 0.72 * (b.now() - arrive);
  // The other hand carries it to its own side, looks at it briefly, puts it down there.
  b.key(b.dur(0.6), Anchor::kBody, tr + Vec3(-b.u(0.08, 0.14), b.u(0.0, 0.06), b.u(-0.02, 0.03)));
  b.free_last();
  b.hold(b.dur(0.4));
  b.key(b.dur(0.8), Anchor::kRest, Vec3(-b.u(0.20, 0.30), 0.07, b.u(-0.03, 0.03)), Vec3::Zero(), Align::kCentre, true);
  b.key(b.dur(0.45), Anchor::kRest, Vec3(-b.u(0.22, 0.32), 0, b.u(-0.03, 0.03)));
  Program out = b.finish(false);
  out.put_back = true;  // it is put down, by the other hand
  return out;
}

Program pass(Builder& b) {
  b.lift_off();
  // Extended toward a partner standing in front, at chest height.
  b.key(b.dur(0.9), Anchor::kPartner, Vec3(b.u(-0.05, 0.08), b.u(-0.10, 0.05), b.u(-0.06, 0.04)));
  b.free_last();
  b.head(0.3, Look::kPartner);
  b.posture(b.now(), b.u(0.08, 0.18));
  b.hold(b.dur(0.7));  // the partner takes it
  b.posture(b.now() + 0.6, 0);
  return b.finish(false);
}

Program lift(Builder& b) {
  b.lift_off();
  b.key(b.dur(0.6), Anchor::kBody, Vec3(b.u(0.02, 0.08), b.u(0.05, 0.15), b.u(0.20, 0.28)), Vec3::Zero(), Align::kCentre, true);
  b.free_last();
  b.key(b.dur(0.7), Anchor::kCrown, Vec3(b.u(0.02, 0.10), b.u(0.12, 0.20), b.u(0.16, 0.26)));
  b.free_last();
  b.head(0.4, Look::kObject);
  b.posture(b.now(), -b.u(0.03, 0.08));
  b.hold(b.dur(b.u(0.5, 1.0)));
  b.key(b.dur(0.7), Anchor::kBody, front(b, -0.05, 0.28), Vec3::Zero(), Align::kCentre, true);
  b.free_last();
  b.posture(b.now(), 0);
  return b.finish();
}

Program drink(Builder& b) {
  b.lift_off();
  const ObjectInfo& o = b.obj();
  // First sips: the rim to the lips, tilted 25-45 degrees (a bottle more); a deeper tilt only
  // comes from raising the elbow sideways, which the solver then overdoes.
  const double tilt_max = o.name == "waterbottle" ? 0.95 : o.name == "wineglass" ? 0.75 : o.name == "bowl" ? 0.45 : 0.6;
  const int sips = b.reps(1, 2);
  for (int i = 0; i < sips; ++i) {
    if (i > 0) {
      b.key(b.dur(0.6), Anchor::kBody, front(b, -0.10, 0.26));
      b.hold(b.dur(b.u(0.3, 0.8)));
    }
    const double tilt = -b.u(0.6, 1.0) * tilt_max;
    auto& k = b.key(b.dur(0.9), Anchor::kMouth, Vec3(0, b.u(-0.012, 0.0), b.u(0.0, 0.008)), Vec3(0.35 * tilt, 0, 0), Align::kNear);
    (void)k;
    auto& s = b.key(b.dur(0.5), Anchor::kMouth, Vec3(0, b.u(-0.012, 0.0), 0.002), Vec3(tilt, 0, 0), Align::kNear);
    (void)s;
    b.head(s.t - 0.5, Look::kPosture, Vec3(-b.u(0.05, 0.12), 0, 0));
    b.head(s.t, Look::kPosture, Vec3(-b.u(0.18, 0.30), 0, 0));
    b.hold(b.dur(b.u(0.6, 1.3)));
    b.head(b.now() + 0.2, Look::kObject);
  }
  return b.finish();
}

Program brush(Builder& b) {
  b.lift_off();
  // The head end (-x of the object, the handle is +x) at the mouth, the handle to the side.
  auto& k = b.key(b.dur(0.9), Anchor::kMouth, Vec3(0.015, b.u(-0.01, 0.005), 0.004), tilt_zxy(0, 0, b.u(-0.15, 0.05)), Align::kNear);
  k.near_dir = -Vec3::UnitX();
  const double t0 = b.now();
  b.head(t0 - 0.4, Look::kPosture, Vec3(b.u(-0.05, 0.05), 0, 0));
  b.hold(b.dur(b.u(2.0, 3.0)));
  b.osc(t0 + 0.1, b.now() - 0.1, b.u(3.0, 4.0), Vec3(0.015, b.u(0.0, 0.006), 0), Vec3(0, b.u(0.05, 0.12), 0));
  b.head(b.now() + 0.2, Look::kObject);
  return b.finish();
}

Program eat(Builder& b) {
  b.lift_off();
  const bool long_obj = elongated(b.obj());
  const int bites = b.reps(1, 2);
  for (int i = 0; i < bites; ++i) {
    auto& k = b.key(b.dur(0.9), Anchor::kMouth, Vec3(long_obj ? 0.0 : 0.0, b.u(-0.01, 0.0), 0.004),
                    long_obj ? tilt_zxy(b.u(0.3, 0.6), 0, b.u(0.5, 0.8)) : Vec3::Zero(), Align::kNear);
    if (long_obj) k.near_dir = -Vec3::UnitX();
    b.head(k.t - 0.2, Look::kPosture, Vec3(b.u(-0.02, 0.08), 0, 0));
    b.hold(b.dur(b.u(0.4, 0.7)));  // bite
    b.key(b.dur(0.6), Anchor::kBody, front(b, -0.12, 0.24));
    b.head(b.now() - 0.3, Look::kObject);
    b.hold(b.dur(b.u(0.5, 1.1)));  // chew
  }
  return b.finish();
}

Program peel(Builder& b) {
  b.lift_off();
  const ObjectInfo& o = b.obj();
  Program& p = b.program();
  p.other = OtherHand::kAssist;
  if (o.name == "banana") {
    // The banana upright in front of the chest; the other hand pulls the peel down.
    b.key(b.dur(0.8), Anchor::kBody, front(b, -0.06, 0.28), tilt_zxy(1.4, 0, 0));
    const double t0 = b.now();
    const double top = 0.5 * o.size.x() + 0.035;
    const int n = b.reps(2, 3);
    b.assist(t0 - 0.5, Vec3(-0.05, top + 0.03, 0.03), Vec3(0, -1, 0), Vec3(0, 0, 1), true);
    double t = t0;
    for (int i = 0; i < n; ++i) {
      const double a = 2.1 * i / std::max(1, n);
      const Vec3 side(-std::cos(a) * 0.05, 0, std::sin(a) * 0.05);
      b.assist(t + 0.35, side + Vec3(0, top + 0.015, 0), -side.normalized(), Vec3(0, -1, 0));
      b.assist(t + 0.9, side * 1.3 + Vec3(0, 0.02, 0), -side.normalized(), Vec3(0, -1, 0));
      t += 1.0;
    }
    b.hold(t - t0 + 0.2);
  } else {
    // A knife: short strokes toward the thumb, the other hand holds the fruit ahead of the blade.
    b.key(b.dur(0.8), Anchor::kBody, front(b, -0.12, 0.28), tilt_zxy(0, 0, b.u(0.3, 0.6)));
    const double t0 = b.now();
    b.assist(t0 - 0.4, Vec3(-0.5 * o.size.x() - 0.06, 0.01, 0.02), Vec3(1, 0, 0), Vec3(0, 0, 1));
    b.hold(b.dur(b.u(2.0, 2.8)));
    b.assist(b.now(), Vec3(-0.5 * o.size.x() - 0.06, 0.01, 0.02), Vec3(1, 0, 0), Vec3(0, 0, 1));
    b.osc(t0, b.now(), b.u(1.2, 1.8), Vec3(-0.012, -0.01, -0.02), Vec3(0, 0, 0.15), true);
  }
  return b.finish();
}

Program takepicture(Builder& b) {
  b.lift_off();
  const int shots = b.reps(1, 2);
  for (int i = 0; i < shots; ++i) {
    auto& k = b.key(b.dur(0.9), Anchor::kEyes, Vec3(b.u(-0.01, 0.02), b.u(-0.015, 0.01), b.u(0.05, 0.09)),
                    tilt_zxy(b.u(-0.05, 0.05), b.u(-0.05, 0.05), b.u(-0.1, 0.1)), Align::kNear);
    b.head(k.t - 0.3, Look::kPosture, Vec3(b.u(-0.05, 0.05), 0, 0));
    const double t0 = b.now();
    b.hold(b.dur(b.u(1.0, 1.6)));
    b.osc(t0 + 0.4, t0 + 0.7, 3.0, Vec3(0, -0.003, 0), Vec3::Zero(), true);  // the shutter press
    if (i + 1 < shots) {
      b.key(b.dur(0.6), Anchor::kBody, front(b, -0.12, 0.28));
      b.head(b.now() - 0.3, Look::kObject);
      b.hold(b.dur(0.5));
    }
  }
  b.head(b.now() + 0.2, Look::kObject);
  return b.finish();
}

Program see(Builder& b) {
  b.lift_off();
  if (b.obj().name == "binoculars") {
    b.key(b.dur(0.9), Anchor::kEyes, Vec3(0, b.u(-0.01, 0.005), 0.012), Vec3::Zero(), Align::kNear);
    const double t0 = b.now();
    b.head(t0 - 0.3, Look::kPosture, Vec3(b.u(-0.08, 0.0), 0, 0));
    // Scanning the view: the trunk turns, the binoculars turn with the head.
    const double yaw = b.u(0.12, 0.25) * (b.chance(0.5) ? 1 : -1);
    const double d = b.dur(b.u(2.0, 3.0));
    b.posture(t0 + 0.3 * d, 0, yaw);
    b.posture(t0 + 0.7 * d, 0, -0.6 * yaw);
    b.posture(t0 + d, 0, 0);
    auto& a = b.key(0.3 * d, Anchor::kEyes, Vec3(0, 0, 0.012), tilt_zxy(0, 0, yaw), Align::kNear);
    (void)a;
    b.key(0.4 * d, Anchor::kEyes, Vec3(0, 0, 0.012), tilt_zxy(0, 0, -0.6 * yaw), Align::kNear);
    b.key(0.3 * d, Anchor::kEyes, Vec3(0, 0, 0.012), Vec3::Zero(), Align::kNear);
    b.head(b.now() + 0.2, Look::kObject);
  } else {
    // Reading a clock face: held up facing the eyes.
    b.key(b.dur(0.9), Anchor::kEyes, Vec3(b.u(0.02, 0.06), b.u(-0.14, -0.08), b.u(0.28, 0.34)), tilt_zxy(0, b.u(0.1, 0.3), 0));
    b.hold(b.dur(b.u(1.2, 2.0)));
  }
  return b.finish();
}

Program wear(Builder& b) {
  b.lift_off();
  const ObjectInfo& o = b.obj();
  if (o.name == "headphones") {
    b.key(b.dur(0.7), Anchor::kCrown, Vec3(0, 0.12, 0.06), Vec3::Zero(), Align::kCentre, true);
    b.key(b.dur(0.6), Anchor::kCrown, Vec3(0, 0.5 * o.size.y() - 0.1, 0.0), Vec3::Zero(), Align::kCentre);
    b.head(b.now() - 0.5, Look::kPosture, Vec3(0.05, 0, 0));
    b.hold(b.dur(b.u(1.0, 1.6)));
    b.key(b.dur(0.6), Anchor::kCrown, Vec3(0, 0.12, 0.08), Vec3::Zero(), Align::kCentre, true);
  } else if (o.name == "watch") {
    // The other forearm comes up in front; the watch goes to its wrist.
    Program& p = b.program();
    p.other = OtherHand::kAssist;
    b.key(b.dur(0.8), Anchor::kBody, Vec3(-0.10, -0.12, 0.26), tilt_zxy(0, 0, 0.4));
    const double t0 = b.now();
    b.assist(t0 - 0.6, Vec3(-0.10, -0.01, 0.02), Vec3(0, -1, 0), Vec3(-1, 0, 0.3));
    b.hold(b.dur(b.u(1.2, 1.8)));
    b.osc(t0 + 0.2, b.now() - 0.2, 1.5, Vec3(0.004, 0.004, 0), Vec3(0, 0, 0.1));
    b.assist(b.now(), Vec3(-0.10, -0.01, 0.02), Vec3(0, -1, 0), Vec3(-1, 0, 0.3));
  } else {
    // Eyeglasses: onto the face, a moment, off again.
    b.key(b.dur(0.8), Anchor::kEyes, Vec3(0, 0.01, 0.04), Vec3::Zero(), Align::kNear, true);
    b.key(b.dur(0.5), Anchor::kEyes, Vec3(0, 0.0, 0.004), Vec3::Zero(), Align::kNear);
    b.head(b.now() - 0.4, Look::kPosture, Vec3(0.03, 0, 0));
    b.hold(b.dur(b.u(1.0, 1.6)));
    b.key(b.dur(0.5), Anchor::kEyes, Vec3(0, 0.01, 0.06), Vec3::Zero(), Align::kNear, true);
  }
  b.head(b.now(), Look::kObject);
  return b.finish();
}

Program play(Builder& b) {
  const ObjectInfo& o = b.obj();
  if (o.name == "train") {
    // Pushed along the table, back and forth.
    const int n = b.reps(2, 3);
    for (int i = 0; i < n; ++i) {
      const double s = (i % 2 ? -1 : 1) * b.u(0.10, 0.16);
      b.key(b.dur(0.8), Anchor::kRest, Vec3(-s, 0, b.u(-0.02, 0.06)), tilt_zxy(0, 0, 0));
    }
    b.key(b.dur(0.7), Anchor::kRest, Vec3(0, 0, 0));
    Program p = b.finish(false);
    p.put_back = true;
    return p;
  }
  b.lift_off();
  if (o.name == "flute") {
    // Across the mouth, extending to the acting side.
    b.key(b.dur(1.0), Anchor::kMouth, Vec3(0.5 * o.size.x() - 0.07, -0.01, 0.035));
    const double t0 = b.now();
    b.head(t0 - 0.3, Look::kPosture, Vec3(0.05, -0.1, 0.1));
    b.hold(b.dur(b.u(2.0, 3.0)));
    b.osc(t0, b.now(), 0.5, Vec3(0.005, 0.004, 0.0), Vec3(0, 0.03, 0.02));
  } else {
    // A game controller held low in front, eyes on a screen ahead.
    b.key(b.dur(0.8), Anchor::kBody, Vec3(-0.5 * o.size.x() + 0.02, b.u(-0.20, -0.12), b.u(0.24, 0.30)), tilt_zxy(0, b.u(-0.5, -0.3), 0));
    const double t0 = b.now();
    b.head(t0 - 0.2, Look::kAhead, Vec3(0.15, 0, 0));
    b.hold(b.dur(b.u(2.0, 3.0)));
    b.osc(t0, b.now(), b.u(2.0, 3.0), Vec3(0.006, 0.005, 0.003), Vec3(0.05, 0.08, 0.04));
  }
  b.head(b.now() + 0.1, Look::kObject);
  return b.finish();
}

Program clean(Builder& b) {
  b.lift_off();
  const ObjectInfo& o = b.obj();
  Program& p = b.program();
  p.other = OtherHand::kAssist;
  b.key(b.dur(0.8), Anchor::kBody, front(b, -0.08, 0.30));
  b.free_last();
  const double t0 = b.now();
  const Vec3 wipe(-0.5 * o.size.x() + 0.01, 0.5 * o.size.y() + 0.05, 0.0);
  b.assist(t0 - 0.5, wipe, Vec3(0, -1, 0), Vec3(1, 0, 0.3));
  b.hold(b.dur(b.u(2.0, 2.8)));
  b.assist(b.now(), wipe, Vec3(0, -1, 0), Vec3(1, 0, 0.3));
  p.assist_oscillation = {t0, b.now(), b.u(1.5, 2.2), Vec3(0.025, 0, 0.012), Vec3::Zero(), 0, false};
  return b.finish();
}

Program browse(Builder& b) {
  b.lift_off();
  const bool phone = b.obj().name == "phone";
  b.key(b.dur(0.8), Anchor::kBody, front(b, -0.16, 0.26), phone ? tilt_zxy(0, -b.u(0.6, 0.9), 0) : tilt_zxy(0, b.u(0.4, 0.7), 0));
  const double t0 = b.now();
  b.hold(b.dur(b.u(2.0, 3.0)));
  // Thumb taps and swipes move the object a little.
  b.osc(t0, b.now(), b.u(1.2, 2.0), Vec3(0.002, 0.003, 0.002), Vec3(0.03, 0.02, 0.0), true);
  return b.finish();
}

Program inspect(Builder& b) {
  b.lift_off();
  b.key(b.dur(0.9), Anchor::kEyes, Vec3(b.u(0.0, 0.06), b.u(-0.16, -0.08), b.u(0.28, 0.36)));
  b.free_last();
  const double t0 = b.now();
  const double d = b.dur(b.u(1.8, 2.8));
  // Turned over in the hand: two slow rotations.
  const double y1 = b.u(0.4, 0.8) * (b.chance(0.5) ? 1 : -1), x1 = b.u(-0.4, 0.4);
  b.key(0.45 * d, Anchor::kEyes, Vec3(b.u(0.0, 0.06), b.u(-0.14, -0.08), b.u(0.28, 0.34)), tilt_zxy(b.u(-0.3, 0.3), x1, y1));
  b.free_last();
  b.key(0.55 * d, Anchor::kEyes, Vec3(b.u(0.0, 0.06), b.u(-0.14, -0.08), b.u(0.28, 0.34)), tilt_zxy(b.u(-0.3, 0.3), -x1, -0.7 * y1));
  b.free_last();
  b.osc(t0, b.now(), 0.5, Vec3(0.01, 0.01, 0.01), Vec3(0.05, 0.05, 0.05));
  b.key(b.dur(0.5), Anchor::kEyes, Vec3(0.03, -0.12, 0.31));
  b.free_last();
  return b.finish();
}

Program pour(Builder& b) {
  b.lift_off();
  const ObjectInfo& o = b.obj();
  const double max_tilt = o.name == "teapot" ? 0.8 : 1.5;
  // Over the table toward the midline, above an imagined glass.
  const Vec3 over(-b.u(0.10, 0.18), b.u(0.14, 0.22), b.u(0.02, 0.08));
  b.key(b.dur(0.8), Anchor::kRest, over);
  b.posture(b.now(), b.u(0.04, 0.1));
  b.free_last();
  // Pouring: the forearm pronates, tipping the object toward the midline.
  auto& k = b.key(b.dur(0.7), Anchor::kRest, over + Vec3(0, 0.02, 0));
  k.free = o.hands < 2;
  k.pronation = k.free ? b.u(0.7, 1.0) * max_tilt : 0;
  if (!k.free) k.tilt = tilt_zxy(b.u(0.7, 1.0) * max_tilt, 0, 0);
  const double t0 = b.now();
  b.hold(b.dur(b.u(1.0, 1.8)));
  b.osc(t0, b.now(), 0.6, Vec3::Zero(), Vec3(0, 0, 0.06));
  b.key(b.dur(0.6), Anchor::kRest, over, Vec3::Zero());
  b.free_last();
  return b.finish();
}

Program use(Builder& b) {
  const ObjectInfo& o = b.obj();
  if (o.name == "mouse") {
    // Slid about on the table.
    for (int i = 0; i < b.reps(3, 4); ++i)
      b.key(b.dur(0.55), Anchor::kRest, Vec3(b.u(-0.05, 0.05), 0, b.u(-0.04, 0.04)));
    b.key(b.dur(0.5), Anchor::kRest, Vec3::Zero());
    Program p = b.finish(false);
    p.put_back = true;
    return p;
  }
  b.lift_off();
  if (o.name == "hammer") {
    const Vec3 over(-b.u(0.02, 0.08), b.u(0.12, 0.16), b.u(0.0, 0.06));
    b.key(b.dur(0.8), Anchor::kRest, over, tilt_zxy(0.2, 0, 0));
    const double t0 = b.now();
    b.hold(b.dur(b.u(2.0, 2.8)));
    b.osc(t0, b.now(), b.u(1.3, 1.8), Vec3(0, -0.07, 0), Vec3(0, 0, -0.3), true);
  } else if (o.name == "doorknob") {
    b.key(b.dur(0.8), Anchor::kBody, front(b, -0.12, 0.34), tilt_zxy(0, 1.3, 0));
    const double t0 = b.now();
    b.hold(b.dur(b.u(1.6, 2.4)));
    b.osc(t0, b.now(), b.u(0.7, 1.0), Vec3::Zero(), Vec3(0, 0, 0.7));
  } else if (o.name == "piggybank") {
    // A coin goes into the slot: the other hand comes over the top.
    Program& p = b.program();
    p.other = OtherHand::kAssist;
    b.key(b.dur(0.8), Anchor::kBody, front(b, -0.12, 0.30));
    b.free_last();
    const double t0 = b.now();
    const Vec3 top(-0.02, 0.5 * o.size.y() + 0.07, 0);
    b.assist(t0 - 0.5, top + Vec3(0, 0.05, 0), Vec3(0, -1, 0), Vec3(0, 0, 1), true);
    b.assist(t0 + 0.5, top, Vec3(0, -1, 0), Vec3(0, 0, 1));
    b.assist(t0 + 1.1, top + Vec3(0, 0.05, 0), Vec3(0, -1, 0), Vec3(0, 0, 1));
    b.hold(b.dur(1.4));
  } else {
    // Scissors and the rest: held in front, small working strokes.
    b.key(b.dur(0.8), Anchor::kBody, front(b, -0.10, 0.32), tilt_zxy(0, 0, b.u(0.8, 1.2)));
    const double t0 = b.now();
    b.hold(b.dur(b.u(1.8, 2.6)));
    b.osc(t0, b.now(), b.u(1.5, 2.2), Vec3(0, 0, 0.01), Vec3(0.08, 0, 0.0), true);
  }
  return b.finish();
}

Program switch_on(Builder& b) {
  b.lift_off();
  // The lamp end (-x) pointing ahead, thumb on the switch; then a sweep of the beam.
  b.key(b.dur(0.9), Anchor::kBody, Vec3(b.u(0.08, 0.14), b.u(-0.06, 0.02), b.u(0.32, 0.40)), tilt_zxy(0, 0, M_PI / 2));
  const double t0 = b.now();
  b.osc(t0 + 0.2, t0 + 0.6, 2.5, Vec3(0, -0.003, 0), Vec3::Zero(), true);
  const double s = b.u(0.25, 0.45);
  b.key(b.dur(0.8), Anchor::kBody, Vec3(0.04, -0.02, 0.38), tilt_zxy(0, 0, M_PI / 2 + s));
  b.key(b.dur(0.9), Anchor::kBody, Vec3(0.14, -0.03, 0.36), tilt_zxy(0, 0, M_PI / 2 - 0.6 * s));
  b.head(t0, Look::kAhead);
  b.head(b.now() + 0.2, Look::kObject);
  return b.finish();
}

Program cook(Builder& b) {
  b.lift_off();
  // The pan held by its handle over the table, shaken back and forth.
  const Vec3 over(-b.u(0.0, 0.06), b.u(0.08, 0.12), b.u(0.0, 0.04));
  b.key(b.dur(0.8), Anchor::kRest, over);
  const double t0 = b.now();
  b.hold(b.dur(b.u(2.0, 2.8)));
  b.osc(t0, b.now(), b.u(1.2, 1.8), Vec3(0.0, 0.01, 0.035), Vec3(0.06, 0, 0));
  return b.finish();
}

Program toast(Builder& b) {
  b.lift_off();
  b.key(b.dur(0.9), Anchor::kPartner, Vec3(b.u(-0.06, 0.02), b.u(0.10, 0.18), -b.u(0.10, 0.18)));
  b.head(0.5, Look::kPartner);
  const double t0 = b.now();
  b.hold(b.dur(b.u(0.8, 1.2)));
  b.osc(t0 + 0.2, t0 + 0.5, 3.3, Vec3(0, 0, 0.02), Vec3::Zero(), true);  // the clink
  if (b.chance(0.35)) {
    const double tilt = -b.u(0.5, 0.8);
    auto& s = b.key(b.dur(0.8), Anchor::kMouth, Vec3(0, -0.008, 0.003), Vec3(tilt, 0, 0), Align::kNear);
    b.head(s.t, Look::kPosture, Vec3(-0.2, 0, 0));
    b.hold(b.dur(0.8));
  }
  b.head(b.now() + 0.1, Look::kObject);
  return b.finish();
}

Program staple(Builder& b) {
  b.lift_off();
  b.key(b.dur(0.8), Anchor::kBody, front(b, -0.14, 0.30));
  b.free_last();
  const double t0 = b.now();
  b.hold(b.dur(b.u(1.6, 2.2)));
  b.osc(t0, b.now(), b.u(1.2, 1.6), Vec3(0, -0.012, 0), Vec3(0, 0, 0.08), true);
  return b.finish();
}

Program squeeze(Builder& b) {
  b.lift_off();
  b.key(b.dur(0.8), Anchor::kBody, front(b, -0.10, 0.30), b.obj().name == "toothpaste" ? tilt_zxy(-0.6, 0, 0) : Vec3::Zero());
  const double t0 = b.now();
  b.hold(b.dur(b.u(1.6, 2.4)));
  b.osc(t0, b.now(), b.u(1.2, 1.8), Vec3(0, -0.006, 0.004), Vec3(0.05, 0, 0.06), true);
  return b.finish();
}

Program set_(Builder& b) {
  b.lift_off();
  const ObjectInfo& o = b.obj();
  Program& p = b.program();
  p.other = OtherHand::kAssist;
  b.key(b.dur(0.8), Anchor::kBody, front(b, -0.08, 0.30), tilt_zxy(0, b.u(0.1, 0.3), 0));
  const double t0 = b.now();
  const Vec3 knob(-0.3 * o.size.x(), 0.5 * o.size.y() + 0.055, -0.01);
  b.assist(t0 - 0.5, knob + Vec3(0, 0.03, 0), Vec3(0, -1, 0), Vec3(0.3, 0, 1), true);
  b.assist(t0, knob, Vec3(0, -1, 0), Vec3(0.3, 0, 1));
  b.hold(b.dur(b.u(1.6, 2.4)));
  b.assist(b.now(), knob, Vec3(0, -1, 0), Vec3(0.3, 0, 1));
  p.assist_oscillation = {t0, b.now(), b.u(0.8, 1.2), Vec3::Zero(), Vec3(0, 0.5, 0), 0, false};
  return b.finish();
}

Program open(Builder& b) {
  b.lift_off();
  const ObjectInfo& o = b.obj();
  Program& p = b.program();
  p.other = OtherHand::kAssist;
  const bool upright = o.size.y() > o.size.x();
  Vec3 cap;
  if (upright) {
    b.key(b.dur(0.8), Anchor::kBody, front(b, -0.16, 0.28));
    cap = Vec3(-0.01, 0.5 * o.size.y() + 0.06, 0);
  } else {
    b.key(b.dur(0.8), Anchor::kBody, front(b, -0.08, 0.30));
    cap = Vec3(-0.5 * o.size.x() - 0.06, 0.01, 0);
  }
  const double t0 = b.now();
  b.assist(t0 - 0.5, cap + Vec3(0, 0.03, 0.02), upright ? Vec3(0, -1, 0) : Vec3(1, 0, 0), Vec3(0, 0, 1), true);
  b.assist(t0, cap, upright ? Vec3(0, -1, 0) : Vec3(1, 0, 0), Vec3(0, 0, 1));
  b.hold(b.dur(b.u(1.8, 2.6)));
  b.assist(b.now(), cap, upright ? Vec3(0, -1, 0) : Vec3(1, 0, 0), Vec3(0, 0, 1));
  p.assist_oscillation = {t0, b.now(), b.u(1.0, 1.4), Vec3::Zero(), upright ? Vec3(0, 0.6, 0) : Vec3(0.6, 0, 0), 0, false};
  return b.finish();
}

Program chop(Builder& b) {
  b.lift_off();
  // Blade edge down above the table, chopping strokes.
  const Vec3 over(-b.u(0.04, 0.10), b.u(0.06, 0.09), b.u(0.02, 0.08));
  b.key(b.dur(0.8), Anchor::kRest, over, tilt_zxy(0, M_PI / 2, 0), Align::kBottom);
  const double t0 = b.now();
  b.hold(b.dur(b.u(2.0, 2.8)));
  b.osc(t0, b.now(), b.u(1.6, 2.4), Vec3(0, -0.05, 0), Vec3(0, 0, -0.15), true);
  b.key(b.dur(0.5), Anchor::kRest, over + Vec3(0, 0.03, 0), Vec3::Zero(), Align::kBottom);
  return b.finish();
}

Program screw(Builder& b) {
  b.lift_off();
  // Up into a socket overhead in front, turned by the wrist.
  b.key(b.dur(1.0), Anchor::kCrown, Vec3(b.u(0.04, 0.10), b.u(0.10, 0.18), b.u(0.22, 0.30)));
  const double t0 = b.now();
  b.posture(t0, -0.05);
  b.hold(b.dur(b.u(1.8, 2.6)));
  b.osc(t0, b.now(), b.u(0.7, 1.0), Vec3::Zero(), Vec3(0, 0.7, 0));
  b.posture(b.now(), 0);
  return b.finish();
}

Program call(Builder& b) {
  b.lift_off();
  // Held against the ear, the palm toward the head, the fingers up and back.
  auto& k = b.key(b.dur(1.0), Anchor::kEar, Vec3(0.012, b.u(-0.035, -0.015), b.u(0.015, 0.035)), Vec3::Zero(), Align::kNear);
  k.near_dir = -Vec3::UnitX();
  k.hand_oriented = true;
  k.palm = Vec3(-1, 0, b.u(-0.1, 0.1));
  k.fingers = Vec3(0, b.u(0.6, 0.9), -0.6);
  const double t0 = b.now();
  b.head(t0 - 0.4, Look::kPosture, Vec3(b.u(0.0, 0.1), 0, b.u(0.05, 0.15)));
  b.hold(b.dur(b.u(1.3, 2.4)));
  b.head(t0 + 0.8, Look::kPosture, Vec3(b.u(0.05, 0.15), b.u(-0.1, 0.1), b.u(0.05, 0.15)));
  b.head(b.now(), Look::kPosture, Vec3(0.05, 0, 0.1));
  b.head(b.now() + 0.4, Look::kObject);
  return b.finish();
}

Program shake(Builder& b) {
  b.lift_off();
  const ObjectInfo& o = b.obj();
  if (o.name == "hand") {
    // A handshake: forward, pumped up and down.
    b.key(b.dur(0.9), Anchor::kPartner, Vec3(b.u(-0.04, 0.04), -b.u(0.12, 0.20), -b.u(0.06, 0.12)));
    b.free_last();
    b.head(0.4, Look::kPartner);
    const double t0 = b.now();
    b.hold(b.dur(b.u(1.2, 1.8)));
    b.osc(t0, b.now(), b.u(2.0, 2.8), Vec3(0, 0.03, 0), Vec3(0.15, 0, 0));
  } else {
    b.key(b.dur(0.8), Anchor::kBody, front(b, -0.06, 0.30));
    b.free_last();
    const double t0 = b.now();
    b.hold(b.dur(b.u(1.4, 2.0)));
    b.osc(t0, b.now(), b.u(3.2, 4.5), Vec3(0.01, 0.035, 0), Vec3(0, 0, 0.12));
  }
  return b.finish();
}

Program fly(Builder& b) {
  b.lift_off();
  // A swoop in front of the body, banking into the turns.
  const double w = b.u(0.18, 0.26), h = b.u(0.12, 0.22);
  b.key(b.dur(0.8), Anchor::kBody, Vec3(w, 0.0, 0.30), tilt_zxy(-0.4, 0, 0.3), Align::kCentre, true);
  b.key(b.dur(0.8), Anchor::kBody, Vec3(0.0, h, 0.40), tilt_zxy(0.0, -0.2, 0.0), Align::kCentre, true);
  b.key(b.dur(0.8), Anchor::kBody, Vec3(-0.8 * w, 0.02, 0.32), tilt_zxy(0.5, 0, -0.3), Align::kCentre, true);
  b.key(b.dur(0.9), Anchor::kBody, Vec3(0.06, -0.06, 0.28), tilt_zxy(-0.2, 0.1, 0.0));
  return b.finish();
}

Program stamp(Builder& b) {
  b.lift_off();
  const int n = b.reps(2, 3);
  for (int i = 0; i < n; ++i) {
    const Vec3 at(-b.u(0.04, 0.14), 0, b.u(0.0, 0.10));
    b.key(b.dur(0.5), Anchor::kRest, at + Vec3(0, 0.07, 0), Vec3::Zero(), Align::kCentre, true);
    b.key(b.dur(0.35), Anchor::kRest, at);
    b.hold(b.dur(0.25));  // pressed
    b.key(b.dur(0.3), Anchor::kRest, at + Vec3(0, 0.06, 0), Vec3::Zero(), Align::kCentre, true);
  }
  return b.finish();
}

}  // namespace

Program retimed(const Program& p, const std::vector<double>& key_times) {
  Program q = p;
  const auto map = [&](double t) {
    const auto& k = p.keys;
    if (k.size() < 2 || t <= k.front().t) return t;
    for (size_t i = 1; i < k.size(); ++i) {
      if (t <= k[i].t) {
        const double s = (t - k[i - 1].t) / std::max(1e-9, k[i].t - k[i - 1].t);
        return key_times[i - 1] + s * (key_times[i] - key_times[i - 1]);
      }
    }
    return key_times.back() + (t - k.back().t);
  };
  for (size_t i = 0; i < q.keys.size(); ++i) q.keys[i].t = key_times[i];
  for (auto& o : q.oscillations) o.t0 = map(o.t0), o.t1 = map(o.t1);
  for (auto& h : q.head) h.t = map(h.t);
  for (auto& k : q.posture) k.t = map(k.t);
  for (auto& a : q.assist) a.t = map(a.t);
  q.assist_oscillation.t0 = map(q.assist_oscillation.t0);
  q.assist_oscillation.t1 = map(q.assist_oscillation.t1);
  q.transfer_arrive = map(q.transfer_arrive);
  q.transfer_grasp = map(q.transfer_grasp);
  q.transfer_release = map(q.transfer_release);
  q.duration = map(q.duration);
  return q;
}

Vec3 tilt_zxy(double z, double x, double y) {
  const Mat3 R = axis_rotation(Vec3::UnitY(), y) * axis_rotation(Vec3::UnitX(), x) * axis_rotation(Vec3::UnitZ(), z);
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

Program make_program(const std::string& intent, const ObjectInfo& object, Style style) {
  std::mt19937_64 fallback(0);
  if (!style.rng) style.rng = &fallback;
  Builder b(intent, object, style);
  if (intent == "offhand") return offhand(b);
  if (intent == "pass") return pass(b);
  if (intent == "lift") return lift(b);
  if (intent == "drink") return drink(b);
  if (intent == "brush") return brush(b);
  if (intent == "eat") return eat(b);
  if (intent == "peel") return peel(b);
  if (intent == "takepicture") return takepicture(b);
  if (intent == "see") return see(b);
  if (intent == "wear") return wear(b);
  if (intent == "play") return play(b);
  if (intent == "clean") return clean(b);
  if (intent == "browse") return browse(b);
  if (intent == "pour") return pour(b);
  if (intent == "use") return use(b);
  if (intent == "switchON") return switch_on(b);
  if (intent == "cook") return cook(b);
  if (intent == "toast") return toast(b);
  if (intent == "staple") return staple(b);
  if (intent == "squeeze") return squeeze(b);
  if (intent == "set") return set_(b);
  if (intent == "open") return open(b);
  if (intent == "chop") return chop(b);
  if (intent == "screw") return screw(b);
  if (intent == "call") return call(b);
  if (intent == "shake") return shake(b);
  if (intent == "fly") return fly(b);
  if (intent == "stamp") return stamp(b);
  return inspect(b);
}

}  // namespace imos::data
