#include "data/windows.h"

#include <algorithm>
#include <cassert>

#include "body/forward.h"
#include "data/choreographer.h"
#include "io/npz.h"
#include "math/rotation.h"
#include "objects/catalog.h"

namespace imos::data {

namespace {

int index_of(const std::vector<std::string>& list, const std::string& name) {
  const auto it = std::find(list.begin(), list.end(), name);
  return it == list.end() ? -1 : static_cast<int>(it - list.begin());
}

}  // namespace

const std::vector<std::string>& imos_object_list() {
  static const std::vector<std::string> list = {
      "cylinderlarge", "mug", "elephant", "hand", "cubelarge", "stanfordbunny", "airplane",
      "alarmclock", "banana", "body", "bowl", "cubesmall", "cup", "doorknob", "cubemedium",
      "eyeglasses", "flashlight", "flute", "gamecontroller", "hammer", "headphones", "knife",
      "lightbulb", "mouse", "phone", "piggybank", "pyramidlarge", "pyramidsmall", "pyramidmedium",
      "duck", "scissors", "spherelarge", "spheresmall", "stamp", "stapler", "table", "teapot",
      "toruslarge", "torussmall", "train", "watch", "cylindersmall", "waterbottle", "torusmedium",
      "cylindermedium", "spheremedium", "wristwatch", "wineglass", "camera", "binoculars",
      "fryingpan", "toothpaste", "apple", "toothbrush"};
  return list;
}

KeyFrames select_key_frames(const Motion& m, int key_frames) {
  return m.contact.rows() == m.num_frames() ? select_key_frames(m.contact, key_frames) : KeyFrames{};
}

KeyFrames select_key_frames(const ContactTrack& contact, int key_frames) {
  KeyFrames k;
  const int F = static_cast<int>(contact.rows());
  for (int f = 0; f < F; ++f) {
    if (contact(f, 0) || contact(f, 1)) {
      if (k.first < 0) k.first = f;
      k.last = f;
    }
  }
  if (k.first < 0) return k;
  k.step = (k.last - k.first) / key_frames;
  if (k.step < 1) {
    k.step = 1;
    k.step_guarded = true;
  }
  for (int f = k.first; f < k.last && static_cast<int>(k.frames.size()) < key_frames; f += k.step)
    k.frames.push_back(f);
  return k;
}

namespace {

// Why key frames give no window of T frames (empty when they give one).
std::string rejection(const KeyFrames& k, int T) {
  if (k.first < 0) return "no hand contact";
  if (static_cast<int>(k.frames.size()) < T)
    return "contact interval of " + std::to_string(k.last - k.first + 1) + " frames gives " +
           std::to_string(k.frames.size()) + " key frames, fewer than " + std::to_string(T);
  return "";
}

// The window's first T frames at key frames k; m holds the frames up to k.frames[T - 1].
Window cut_window(const Motion& m, const KeyFrames& k, const body::BodyModel& model, const std::string& name, int T) {
  Window w;
  w.sequence = name;
  w.subject = m.subject;
  w.gender = m.gender;
  w.intent = m.intent;
  w.object = m.object_name;
  w.intent_index = index_of(objects::intent_list(), m.intent);
  std::vector<std::string> names;
  for (const auto& o : objects::object_catalog()) names.push_back(o.name);
  w.object_index = index_of(names, m.object_name);
  w.object_index_imos = index_of(imos_object_list(), m.object_name);
  w.frames.assign(k.frames.begin(), k.frames.begin() + T);
  w.fps = m.fps / static_cast<float>(k.step);
  w.betas = m.betas;
  w.origin = m.transl.row(w.frames[0]).transpose();

  RowMatrixXf poses(T, 3 * kNumJoints);
  w.transl.resize(T, 3);
  w.object_transl.resize(T, 3);
  RowMatrixX9f objR(T, 9);
  w.contact.resize(T, 2);
  for (int i = 0; i < T; ++i) {
    const int f = w.frames[i];
    poses.row(i) = m.poses.row(f);
    w.transl.row(i) = m.transl.row(f) - w.origin.transpose();
    w.object_transl.row(i) = m.object_translation.row(f) - w.origin.transpose();
    objR.row(i) = m.object_rotation.row(f);
    w.contact(i, 0) = m.contact(f, 0) ? 1.f : 0.f;
    w.contact(i, 1) = m.contact(f, 1) ? 1.f : 0.f;
  }
  w.object_rot6d = math::rot6d_from_matrices(objR);
  // (T*55, 3) axis-angles -> (T*55, 6), the same memory as (T, 55*6).
  const Eigen::Map<const RowMatrixX3f> aa(poses.data(), T * kNumJoints, 3);
  const RowMatrixX6f r6 = math::rot6d_from_axis_angles(aa);
  w.rot6d = Eigen::Map<const RowMatrixXf>(r6.data(), T, 6 * kNumJoints);
  body::ForwardOptions fo;
  fo.compute_vertices = false;
  w.joints = body::forward(model, poses, w.transl, m.betas, fo).joints;
  return w;
}

}  // namespace

WindowResult make_window(const Motion& m, const body::BodyModel& model, const std::string& name, int T) {
  WindowResult r;
  const KeyFrames k = select_key_frames(m);
  r.reason = rejection(k, T);
  if (!r.reason.empty()) return r;
  r.window = cut_window(m, k, model, name, T);
  r.ok = true;
  return r;
}

WindowResult make_window(const Choreographer& choreographer, const TakeSpec& spec, int rows) {
  assert(rows >= 1 && rows <= kWindowFrames);
  WindowResult r;
  KeyFrames k;
  // The key frames come from the contact track, before any frame is solved: solve up to the
  // last one the rows need (none when the take has no window).
  const Motion head = choreographer.make(spec, [&](const ContactTrack& contact) {
    k = select_key_frames(contact);
    r.reason = rejection(k, kWindowFrames);
    return r.reason.empty() ? k.frames[rows - 1] + 1 : 0;
  });
  if (!r.reason.empty()) return r;
  r.window = cut_window(head, k, choreographer.model(), sequence_name(spec), rows);
  r.ok = true;
  return r;
}

void save_windows(const std::vector<Window>& windows, const std::string& path) {
  const int64_t N = static_cast<int64_t>(windows.size());
  const int64_t T = N ? static_cast<int64_t>(windows[0].frames.size()) : kWindowFrames;
  std::vector<float> rot6d, transl, otransl, orot, contact, joints, betas, origin, fps;
  std::vector<int64_t> intent, object, object_imos;
  std::vector<int32_t> frames;
  std::vector<std::string> subject, gender, sequence, intent_name, object_name;
  const auto append = [](std::vector<float>& v, const float* p, size_t n) { v.insert(v.end(), p, p + n); };
  for (const Window& w : windows) {
    append(rot6d, w.rot6d.data(), w.rot6d.size());
    append(transl, w.transl.data(), w.transl.size());
    append(otransl, w.object_transl.data(), w.object_transl.size());
    append(orot, w.object_rot6d.data(), w.object_rot6d.size());
    append(contact, w.contact.data(), w.contact.size());
    append(joints, w.joints.data(), w.joints.size());
    Eigen::VectorXf b = Eigen::VectorXf::Zero(kNumBetas);
    b.head(std::min<Eigen::Index>(kNumBetas, w.betas.size())) = w.betas.head(std::min<Eigen::Index>(kNumBetas, w.betas.size()));
    append(betas, b.data(), kNumBetas);
    append(origin, w.origin.data(), 3);
    fps.push_back(w.fps);
    intent.push_back(w.intent_index);
    object.push_back(w.object_index);
    object_imos.push_back(w.object_index_imos);
    frames.insert(frames.end(), w.frames.begin(), w.frames.end());
    subject.push_back(w.subject);
    gender.push_back(w.gender);
    sequence.push_back(w.sequence);
    intent_name.push_back(w.intent);
    object_name.push_back(w.object);
  }
  io::Npz z;
  z.set("rot6d", io::NpyArray::from_float32({N, T, kNumJoints, 6}, rot6d.data()));
  z.set("transl", io::NpyArray::from_float32({N, T, 3}, transl.data()));
  z.set("object_transl", io::NpyArray::from_float32({N, T, 3}, otransl.data()));
  z.set("object_rot6d", io::NpyArray::from_float32({N, T, 6}, orot.data()));
  z.set("contact", io::NpyArray::from_float32({N, T, 2}, contact.data()));
  z.set("joints", io::NpyArray::from_float32({N, T, kNumJoints, 3}, joints.data()));
  z.set("betas", io::NpyArray::from_float32({N, kNumBetas}, betas.data()));
  z.set("origin", io::NpyArray::from_float32({N, 3}, origin.data()));
  z.set("fps", io::NpyArray::from_float32({N}, fps.data()));
  z.set("intent_index", io::NpyArray::from_int64({N}, intent.data()));
  z.set("object_index", io::NpyArray::from_int64({N}, object.data()));
  z.set("object_index_imos", io::NpyArray::from_int64({N}, object_imos.data()));
  z.set("frames", io::NpyArray::from_int32({N, T}, frames.data()));
  z.set("subject", io::NpyArray::from_strings({N}, subject));
  z.set("gender", io::NpyArray::from_strings({N}, gender));
  z.set("sequence", io::NpyArray::from_strings({N}, sequence));
  z.set("intent", io::NpyArray::from_strings({N}, intent_name));
  z.set("object", io::NpyArray::from_strings({N}, object_name));
  const std::vector<std::string>& intents = objects::intent_list();
  z.set("intents", io::NpyArray::from_strings({static_cast<int64_t>(intents.size())}, intents));
  std::vector<std::string> names;
  for (const auto& o : objects::object_catalog()) names.push_back(o.name);
  z.set("objects", io::NpyArray::from_strings({static_cast<int64_t>(names.size())}, names));
  z.save(path);
}

}  // namespace imos::data
