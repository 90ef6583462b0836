// The procedural choreographer: the embedded default dataset. It synthesises GRAB-like
// whole-body sequences (imos-method.md §2: a subject stands at a table with the object on it in
// front of them, reaches, grasps, performs the intent, puts the object back and returns to
// rest) for every (object, intent) pair of the catalog, for ten subjects s1..s10, deterministic
// from a seed.
//
// One take, frame by frame at `fps`:
//   - rest: a relaxed A-pose (arms down at the sides), breathing and a little sway;
//   - reach: the acting hand (or both, for two-handed objects) travels from rest through a
//     lifted via point and a pre-grasp pose to the grasp (minimum-jerk / Catmull-Rom splines),
//     the trunk leans and twists as far as the reach needs (solved against the arm length), the
//     head looks at the object; the fingers open, then close on the object surface
//     (program_grasp.h);
//   - held: the intent's program (program.h) moves the object relative to body landmarks; the
//     holding hand follows the object rigidly (the object's pose in the wrist frame is fixed),
//     the other hand rests, holds, takes over (offhand) or assists;
//   - release and return: the object is set down on the table (or left with the partner for
//     pass), the fingers open, the hand returns to rest.
// The body is solved per frame: trunk (pelvis, spine lean/twist), legs by two-bone IK to
// planted feet (no skating), head look-at, arms by two-bone IK with the swivel (elbow) angle
// chosen against the anatomical limits (consistency.h), fingers from the grasp. The object's
// pose is derived from the posed driving wrist after the pose is rounded to float axis-angles,
// so the stored object follows the stored hand exactly.
//
// Variation (the CVAE learns diversity from it): ten subjects with fixed shapes (betas drawn
// from the subject id), GRAB's gender labels (s1, s2, s8, s9, s10 male; s3-s7 female), a
// per-subject speed and handedness (s4 and s8 are left-handed; the others use the left hand in
// ~15% of takes), and per take: object placement and yaw on the table, grasp approach and
// height, speed, amplitude, repetitions, timing jitter and small smooth style noise.
//
// World: metres, Y up, floor y = 0, the subject faces +Z at x = z = 0; the table top is at
// ChoreographerOptions::table_height (0.85 m: GRAB's subjects stand at a waist-high table, a
// little above a dining table's 0.75 m, so they reach down without crouching), its front edge
// 0.20 m ahead of the pelvis, the objects 0.28-0.38 m ahead.
#ifndef IMOS_DATA_CHOREOGRAPHER_H_
#define IMOS_DATA_CHOREOGRAPHER_H_

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "data/program_grasp.h"
#include "data/program_rig.h"
#include "data/windows.h"
#include "io/motion.h"

namespace imos::data {

/// One of the ten subjects.
struct SubjectProfile {
  std::string id;                 ///< "s1".."s10"
  std::string gender;             ///< GRAB's label: "male" / "female" (the body stays neutral)
  Eigen::VectorXf betas;          ///< (10) shape, drawn deterministically from the id
  double left_hand_rate = 0.15;   ///< probability of acting with the left hand
  double speed = 1;               ///< personal tempo (> 1 faster)
  double amplitude = 1;           ///< personal expansiveness
};

/// "s1".."s10".
const std::vector<std::string>& subject_ids();
/// Throws std::invalid_argument for an unknown subject.
SubjectProfile subject_profile(const std::string& id);
/// IMoS's subject split: "val" for s1, "test" for s10, "train" for s2..s9.
std::string split_of(const std::string& subject);

struct TakeSpec {
  std::string subject, object, intent;
  int take = 1;          ///< 1-based take number
  uint64_t seed = 0;     ///< the dataset seed; the take's own seed is derived (take_seed)
  /// (10) a body shape to perform the take with instead of the subject's own (synthesis seeds
  /// its initial state with the user's betas); empty: the subject's. Style stays the subject's.
  Eigen::VectorXf betas;
};
/// "{subject}_{object}_{intent}_{take}", the sequence file stem.
std::string sequence_name(const TakeSpec& spec);
/// The take's generator seed: a hash of the dataset seed, subject, object, intent and take.
uint64_t take_seed(const TakeSpec& spec);

struct ChoreographerOptions {
  double fps = 120;            ///< GRAB's rate
  double table_height = 0.85;  ///< metres
  double table_edge = 0.20;    ///< z of the table's front edge, metres
};

/// How many of a take's first frames to solve, given its whole contact track.
using FramesToSolve = std::function<int(const ContactTrack& contact)>;

/// What one take did, besides the motion (for reports and tests).
struct TakeInfo {
  std::string hand;            ///< "left", "right" or "both"
  double grasp_clearance = 0;  ///< min hand-object distance at the grasp (hand-local), m
  int reach_frame = 0, grasp_frame = 0, release_frame = 0;
  double table_height = 0.8;
};

/// Generates takes. Caches the subjects' rigs and the objects' geometry; thread-safe.
class Choreographer {
 public:
  explicit Choreographer(const body::BodyModel& model, const ChoreographerOptions& options = {});

  /// One sequence: a Motion at options.fps with subject, gender, seed (take_seed) and labels.
  /// Throws std::invalid_argument for an unknown subject, object or intent.
  Motion make(const TakeSpec& spec, TakeInfo* info = nullptr) const;
  /// The first frames of make(spec): as many as `frames_to_solve` asks for (clamped to the
  /// take's F), once the timeline gives the take's contact track and before any frame is
  /// solved. A frame is solved from the ones before it, so they have make(spec)'s values; when
  /// only the start of a take is needed (synthesis's initial state), the rest is not solved.
  Motion make(const TakeSpec& spec, const FramesToSolve& frames_to_solve, TakeInfo* info = nullptr) const;

  const BodyRig& rig(const std::string& subject) const;
  /// The rig of an arbitrary shape (cached by value; synthesis with the user's betas).
  const BodyRig& rig_for_betas(const Eigen::VectorXf& betas) const;
  std::shared_ptr<const ObjectGeometry> object(const std::string& name) const;
  const ChoreographerOptions& options() const { return options_; }
  const body::BodyModel& model() const { return *model_; }

 private:
  const body::BodyModel* model_;
  ChoreographerOptions options_;
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::unique_ptr<BodyRig>> rigs_;  // by subject id, or "betas:<values>"
  mutable std::map<std::string, std::shared_ptr<const ObjectGeometry>> objects_;
};

}  // namespace imos::data

#endif  // IMOS_DATA_CHOREOGRAPHER_H_
