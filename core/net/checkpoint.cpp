#include "net/checkpoint.h"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "io/io_error.h"
#include "io/npz.h"

namespace imos::net {

namespace {

constexpr const char* kWeightPrefix = "weights/";

std::string shape_text(const std::vector<int64_t>& s) {
  std::string t = "(";
  for (size_t i = 0; i < s.size(); ++i) t += (i ? "," : "") + std::to_string(s[i]);
  return t + (s.size() == 1 ? ",)" : ")");
}

std::vector<std::string> string_list(const io::Npz& z, const std::string& key) {
  const io::NpyArray& a = z.at(key);
  if (a.dtype != io::DType::kUnicode || a.shape.size() != 1)
    throw IoError(z.path() + ": key '" + key + "': expected (N,) unicode, got " + a.describe());
  return a.strings;
}

bool all_finite(const float* v, int64_t n) {
  for (int64_t i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

}  // namespace

WeightArray WeightArray::from_floats(std::vector<int64_t> shape, const float* values, int64_t n) {
  WeightArray w;
  w.shape = std::move(shape);
  w.bytes.resize(static_cast<size_t>(n) * sizeof(float));
  std::memcpy(w.bytes.data(), values, w.bytes.size());
  return w;
}

const WeightArray& Checkpoint::weight(const std::string& name, const std::vector<int64_t>& shape) const {
  const auto it = weights.find(name);
  if (it == weights.end())
    throw IoError(path + ": missing key '" + kWeightPrefix + name + "' (the network its config describes needs it)");
  if (it->second.shape != shape)
    throw IoError(path + ": key '" + kWeightPrefix + name + "': expected " + shape_text(shape) + ", got " +
                  shape_text(it->second.shape));
  return it->second;
}

Checkpoint read_checkpoint(const std::string& path) {
  io::Npz z;
  try {
    z = io::Npz::load(path);
  } catch (const IoError& e) {
    throw IoError(std::string(e.what()) + " (expected an imos model file: an npz archive written by imos train)");
  }
  Checkpoint c;
  c.path = path;
  if (!z.has("format")) throw IoError(path + ": not an imos model file (missing key 'format')");
  const std::string format = z.string("format");
  if (format != kCheckpointFormat)
    throw IoError(path + ": key 'format': '" + format + "' is not supported (expected '" + kCheckpointFormat + "')");
  try {
    c.config = ModelConfig::from_json(z.string("config"));
  } catch (const std::invalid_argument& e) {
    throw IoError(path + ": key 'config': " + e.what());
  }
  c.intents = string_list(z, "intents");
  c.objects = string_list(z, "objects");
  std::vector<int64_t> es;
  const std::vector<float> e = z.floats("intent_embeddings", {-1, -1}, "(intents, text_dim)", &es);
  if (es[0] != static_cast<int64_t>(c.intents.size()))
    throw IoError(path + ": key 'intent_embeddings': " + std::to_string(es[0]) + " rows for " +
                  std::to_string(c.intents.size()) + " intents");
  if (!all_finite(e.data(), static_cast<int64_t>(e.size()))) throw IoError(path + ": key 'intent_embeddings': contains NaN or inf");
  c.intent_embeddings = Eigen::Map<const RowMatrixXf>(e.data(), es[0], es[1]);
  // The networks' input sizes follow the vocabulary, not the stored config.
  c.config.text_dim = static_cast<int>(es[1]);
  c.config.num_objects = static_cast<int>(c.objects.size());
  for (const std::string& key : z.keys()) {
    if (key.rfind(kWeightPrefix, 0) != 0) continue;
    io::NpyArray a = z.take(key);
    if (a.dtype != io::DType::kFloat32)
      throw IoError(path + ": key '" + key + "': expected float32, got " + a.describe());
    WeightArray w{std::move(a.shape), std::move(a.bytes)};
    if (!all_finite(w.data(), w.size())) throw IoError(path + ": key '" + key + "': contains NaN or inf");
    c.weights.emplace(key.substr(std::string(kWeightPrefix).size()), std::move(w));
  }
  if (c.weights.empty()) throw IoError(path + ": no 'weights/...' keys (expected the network's parameters)");
  return c;
}

void write_checkpoint(const Checkpoint& c, const std::string& path) {
  io::Npz z;
  z.set("format", io::NpyArray::from_string(kCheckpointFormat));
  z.set("config", io::NpyArray::from_string(c.config.to_json()));
  z.set("intents", io::NpyArray::from_strings({static_cast<int64_t>(c.intents.size())}, c.intents));
  z.set("objects", io::NpyArray::from_strings({static_cast<int64_t>(c.objects.size())}, c.objects));
  z.set("intent_embeddings",
        io::NpyArray::from_float32({c.intent_embeddings.rows(), c.intent_embeddings.cols()}, c.intent_embeddings.data()));
  for (const auto& [name, w] : c.weights) z.set(kWeightPrefix + name, io::NpyArray::from_float32(w.shape, w.data()));
  z.save(path, /*compress=*/false);
}

}  // namespace imos::net
