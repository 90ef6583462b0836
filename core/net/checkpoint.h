// The imos model file (`imos train` writes it, synthesis reads it): a NumPy .npz archive, so
// that a checkpoint is read without libtorch (the CLI and the Python module do not link it)
// and inspected with `numpy.load`.
//
// Keys (format "imos-model-2"):
//   format             ()  unicode  "imos-model-2"
//   config             ()  unicode  ModelConfig as JSON (preset, widths, ablation switches)
//   intents            (N) unicode  the trained intent vocabulary, index = intent id
//   objects            (M) unicode  the trained objects, index = object one-hot position
//   intent_embeddings  (N,D) float32  the intent encoder's output for each trained intent,
//                                     so inference needs no word vectors
//   weights/<name>     float32      every parameter and buffer of the networks, under its
//                                     libtorch module path ("arm.cond_rb.fc1.weight": a
//                                     Linear weight is (out,in)); the body model's FK buffers
//                                     are not stored (they come from the body file)
// Members are stored uncompressed: float weights deflate by ~7 %, and inflating 20 MB would
// cost ~80 ms of every `imos synthesize`.
#ifndef IMOS_NET_CHECKPOINT_H_
#define IMOS_NET_CHECKPOINT_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "math/types.h"
#include "net/model_config.h"

namespace imos::net {

constexpr const char* kCheckpointFormat = "imos-model-2";

/// One float32 array, C order: the npz member's data as read (not converted, not copied: the
/// file is 20 MB, and every copy of it costs this VM ~25-50 ms).
struct WeightArray {
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;  ///< little-endian float32; operator new aligns it for float

  const float* data() const { return reinterpret_cast<const float*>(bytes.data()); }
  int64_t size() const { return static_cast<int64_t>(bytes.size() / sizeof(float)); }
  static WeightArray from_floats(std::vector<int64_t> shape, const float* values, int64_t n);
};

struct Checkpoint {
  ModelConfig config;
  std::vector<std::string> intents, objects;
  RowMatrixXf intent_embeddings;               ///< (intents, text_dim)
  std::map<std::string, WeightArray> weights;  ///< by module path
  std::string path;                            ///< the file it was read from (for messages)

  /// The array `name` with exactly `shape`; throws IoError naming the file and key otherwise.
  const WeightArray& weight(const std::string& name, const std::vector<int64_t>& shape) const;
};

/// Reads and checks a model file: format, config, vocabulary sizes against the embeddings,
/// every weight finite. Throws IoError naming the file (and the key) for a missing file, a
/// file that is not an npz, a foreign or older format, a missing or malformed key, NaN or inf.
Checkpoint read_checkpoint(const std::string& path);

/// Writes `c` to `path` atomically (temporary file, then rename).
void write_checkpoint(const Checkpoint& c, const std::string& path);

}  // namespace imos::net

#endif  // IMOS_NET_CHECKPOINT_H_
