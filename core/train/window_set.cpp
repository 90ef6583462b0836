#include "train/window_set.h"

#include "io/io_error.h"
#include "io/npz.h"

namespace imos::train {

namespace {

torch::Tensor floats(const io::Npz& z, const std::string& key, const std::vector<int64_t>& shape,
                     const std::string& what) {
  std::vector<int64_t> actual;
  std::vector<float> v = z.floats(key, shape, what, &actual);
  for (float x : v)
    if (!std::isfinite(x)) throw IoError(z.path() + ": key '" + key + "': contains NaN or inf");
  return torch::from_blob(v.data(), actual, torch::kFloat32).clone();
}

torch::Tensor ints(const io::Npz& z, const std::string& key, int64_t n) {
  std::vector<int64_t> v = z.ints(key, {n}, "(" + std::to_string(n) + ",)");
  return torch::from_blob(v.data(), {n}, torch::kInt64).clone();
}

std::vector<std::string> strings(const io::Npz& z, const std::string& key) {
  const io::NpyArray& a = z.at(key);
  if (a.dtype != io::DType::kUnicode || a.shape.size() != 1)
    throw IoError(z.path() + ": key '" + key + "': expected (n,) unicode, got " + a.describe());
  return a.strings;
}

}  // namespace

WindowSet WindowSet::select(const torch::Tensor& idx) const {
  WindowSet s = *this;
  for (torch::Tensor* t : {&s.rot6d, &s.transl, &s.obj, &s.joints, &s.betas, &s.intent, &s.object})
    *t = t->index_select(0, idx);
  return s;
}

WindowSet load_windows(const std::string& path) {
  const io::Npz z = io::Npz::load(path);
  WindowSet w;
  w.rot6d = floats(z, "rot6d", {-1, -1, 55, 6}, "(N,T,55,6)");
  const int64_t N = w.rot6d.size(0), T = w.rot6d.size(1);
  const std::string nt = "(" + std::to_string(N) + "," + std::to_string(T);
  w.transl = floats(z, "transl", {N, T, 3}, nt + ",3)");
  w.obj = torch::cat({floats(z, "object_transl", {N, T, 3}, nt + ",3)"), floats(z, "object_rot6d", {N, T, 6}, nt + ",6)")}, 2);
  w.joints = floats(z, "joints", {N, T, 55, 3}, nt + ",55,3)");
  w.betas = floats(z, "betas", {N, 10}, "(" + std::to_string(N) + ",10)");
  w.intent = ints(z, "intent_index", N);
  w.object = ints(z, "object_index", N);
  w.intents = strings(z, "intents");
  w.objects = strings(z, "objects");
  if (N > 0) {
    if (w.intent.min().item<int64_t>() < 0 || w.intent.max().item<int64_t>() >= int64_t(w.intents.size()))
      throw IoError(path + ": key 'intent_index': index out of range of 'intents'");
    if (w.object.min().item<int64_t>() < 0 || w.object.max().item<int64_t>() >= int64_t(w.objects.size()))
      throw IoError(path + ": key 'object_index': index out of range of 'objects'");
  }
  return w;
}

}  // namespace imos::train
