// Training windows: what the IMoS arm and body CVAEs learn from (imos-method.md §1.3-1.4).
//
// From one sequence (a Motion with subject and gender, at any fps):
//   1. the contact interval: first = the first frame with any hand contact, last = the last;
//   2. key frames first + i * step, i = 0, 1, ..., strictly below last, step =
//      max(1, floor((last - first) / 20)) (IMoS divides by 20 and fails on step 0; the guard is
//      §6 item 6), the first 20 kept;
//   3. the first T = 15 of them are the window (k = 4 of which seed the autoregression). A
//      sequence with fewer than T candidate frames (a contact interval shorter than 15 frames)
//      or without contact yields no window; the caller reports it.
// Origin shift as IMoS (shift_to_origin): the body translation of the window's first frame is
// subtracted from the body and object translations on x, y AND z. The subtracted vector is kept
// in `origin`, so absolute positions (the floor at y = 0) can be restored: y_world = y + origin.y.
//
// Stacked file DIR/windows_<split>.npz (docs/dataset.md), N windows, T = 15, float32 unless noted:
//   rot6d (N,T,55,6)  6D of every joint's local rotation: the first two ROWS of R
//   transl (N,T,3)    body (pelvis) translation minus origin, metres
//   object_transl (N,T,3), object_rot6d (N,T,6)   object pose, same shift
//   contact (N,T,2)   [left, right] 0/1
//   joints (N,T,55,3) joint positions from body::forward with the sequence's betas, shifted
//   betas (N,10), origin (N,3), fps (N,) the key-frame rate = sequence fps / step
//   intent_index (N,) int64 (IMoS intent order), object_index (N,) int64 (catalog order),
//   object_index_imos (N,) int64 (IMoS's 54-entry object_list order, -1 if not in it)
//   frames (N,T) int32 source frame numbers; subject, gender, sequence, intent, object (N,) unicode
//   intents (29,) and objects (K,) unicode: the vocabularies the indices refer to
#ifndef IMOS_DATA_WINDOWS_H_
#define IMOS_DATA_WINDOWS_H_

#include <string>
#include <vector>

#include "body/body_model.h"
#include "io/motion.h"
#include "math/types.h"

namespace imos::data {

class Choreographer;
struct TakeSpec;

constexpr int kKeyFrames = 20;     ///< key frames sampled over the contact interval (IMoS)
constexpr int kWindowFrames = 15;  ///< T: key frames used
constexpr int kPastFrames = 4;     ///< k: autoregressive context

/// The contact interval and its key frames.
struct KeyFrames {
  int first = -1, last = -1;  ///< first and last frame with any contact; -1 without contact
  int step = 0;               ///< frames between key frames (>= 1 once first >= 0)
  bool step_guarded = false;  ///< floor((last-first)/20) was 0 and was clamped to 1
  std::vector<int> frames;    ///< up to kKeyFrames frame numbers
};

/// Per-frame hand contact (F,2) uint8 [left, right], as Motion::contact.
using ContactTrack = decltype(Motion::contact);

/// IMoS's temporal sampling (header comment, steps 1-2).
KeyFrames select_key_frames(const Motion& m, int key_frames = kKeyFrames);
/// \overload from the contact track alone.
KeyFrames select_key_frames(const ContactTrack& contact, int key_frames = kKeyFrames);

/// One training window of T frames.
struct Window {
  std::string sequence;           ///< e.g. "s2_cup_drink_1"
  std::string subject, gender, intent, object;
  int intent_index = -1;          ///< IMoS intent order (objects::intent_list())
  int object_index = -1;          ///< catalog order (objects::object_catalog())
  int object_index_imos = -1;     ///< IMoS object_list order, -1 when not listed
  std::vector<int> frames;        ///< (T) source frames
  float fps = 0;                  ///< key-frame rate, Hz
  RowMatrixXf rot6d;              ///< (T, 55*6): numpy (T,55,6)
  RowMatrixX3f transl;            ///< (T,3) metres, shifted
  RowMatrixX3f object_transl;     ///< (T,3) metres, shifted
  RowMatrixX6f object_rot6d;      ///< (T,6)
  RowMatrixXf contact;            ///< (T,2) 0/1 [left, right]
  RowMatrixXf joints;             ///< (T,165): numpy (T,55,3) metres, shifted
  Eigen::VectorXf betas;          ///< (10)
  Eigen::Vector3f origin = Eigen::Vector3f::Zero();  ///< subtracted translation
};

/// Why a sequence gave no window (empty when it gave one).
struct WindowResult {
  bool ok = false;
  std::string reason;
  Window window;
};

/// Builds the window of one sequence. `name` labels it (the file stem).
WindowResult make_window(const Motion& m, const body::BodyModel& model, const std::string& name,
                         int frames = kWindowFrames);
/// The first `rows` (1..T) frames of the window of a choreographer take:
/// make_window(choreographer.make(spec), choreographer.model(), sequence_name(spec)) cut to
/// `rows`, with the same values and the same reason when there is no window, but solving only
/// the take's frames up to key frame rows - 1 (synthesis seeds from k = 4 of them).
WindowResult make_window(const Choreographer& choreographer, const TakeSpec& spec, int rows = kWindowFrames);

/// IMoS's object_list (54 names, one-hot order; imos-method.md §1.12).
const std::vector<std::string>& imos_object_list();

/// Stacks windows into the arrays of the header comment and writes DIR/windows_<split>.npz
/// atomically. An empty list writes N = 0 arrays.
void save_windows(const std::vector<Window>& windows, const std::string& path);

}  // namespace imos::data

#endif  // IMOS_DATA_WINDOWS_H_
