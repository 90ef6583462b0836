// Reading and writing NumPy .npz archives (and the .npy members inside them).
//
// Supported: stored and deflated zip members (through libzip, never hand-parsed), npy format
// versions 1.0, 2.0 and 3.0, little-endian (and byte-order-free) numeric dtypes
// bool, int8/16/32/64, uint8/16/32/64, float32/64, and fixed-width unicode ('<U<n>'), in C or
// Fortran order. Fortran-ordered arrays are transposed to C order on read, so `bytes` is always
// C order. Object arrays ('|O', pickles) are refused with an IoError and never unpickled.
// Big-endian arrays are refused with an IoError.
//
// Every error is an imos::IoError whose message starts with the file path and names the member
// (key) where one is involved: "body.npz: key 'weights': truncated data (expected 2304 bytes, got 17)".
//
// Writing goes to a temporary file beside the target, which is renamed over the target only
// once the archive is complete, so a failed write never leaves a half-written file.
#ifndef IMOS_IO_NPZ_H_
#define IMOS_IO_NPZ_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "io/io_error.h"

namespace imos::io {

enum class DType {
  kBool, kInt8, kInt16, kInt32, kInt64, kUInt8, kUInt16, kUInt32, kUInt64,
  kFloat32, kFloat64, kUnicode
};

/// Numpy's name of a dtype ("float32", "int64", "<U12" shown as "unicode").
std::string dtype_name(DType t);
/// Size in bytes of one element of a numeric dtype (0 for kUnicode).
int dtype_size(DType t);

/// One array. Numeric data is kept as raw little-endian bytes in C order; unicode arrays keep
/// their elements as UTF-8 strings (one per element, C order).
struct NpyArray {
  DType dtype = DType::kFloat32;
  std::vector<int64_t> shape;        ///< () for a 0-d array
  std::vector<uint8_t> bytes;        ///< numel * dtype_size(dtype) bytes, C order (numeric only)
  std::vector<std::string> strings;  ///< numel UTF-8 strings (kUnicode only)

  int64_t numel() const;
  /// "(120,52,3) float64": the shape and dtype, as error messages show them.
  std::string describe() const;
  /// Elements converted to T (any numeric dtype; bool as 0/1). Throws std::logic_error on unicode.
  template <class T> std::vector<T> to_vector() const;

  /// Builders for writing.
  static NpyArray from_float32(std::vector<int64_t> shape, const float* data);
  static NpyArray from_float64(std::vector<int64_t> shape, const double* data);
  static NpyArray from_int32(std::vector<int64_t> shape, const int32_t* data);
  static NpyArray from_int64(std::vector<int64_t> shape, const int64_t* data);
  static NpyArray from_uint8(std::vector<int64_t> shape, const uint8_t* data);
  static NpyArray from_bool(std::vector<int64_t> shape, const bool* data);
  static NpyArray from_string(const std::string& utf8);  ///< 0-d unicode
  static NpyArray from_strings(std::vector<int64_t> shape, std::vector<std::string> utf8);
};

/// Parse one .npy byte buffer; `where` ("file.npz: key 'x'") prefixes every error message.
NpyArray parse_npy(const uint8_t* data, size_t size, const std::string& where);
/// Serialise one array as .npy (format 1.0, or 2.0 when the header needs it).
std::vector<uint8_t> serialize_npy(const NpyArray& a);

/// An .npz archive: named arrays, keys without the ".npy" suffix.
class Npz {
 public:
  Npz() = default;
  /// Read every member of `path`. Throws IoError (missing file, not a zip, truncated or corrupt
  /// member, bad npy header, pickled/object array, unsupported dtype).
  static Npz load(const std::string& path);
  /// Read from memory (used by the fuzzer); `name` stands for the file in messages.
  static Npz load_from_memory(const uint8_t* data, size_t size, const std::string& name);
  /// Write all arrays (deflated when `compress`), atomically (temporary file, then rename).
  void save(const std::string& path, bool compress = true) const;

  bool has(const std::string& key) const { return arrays_.count(key) != 0; }
  /// The array stored under `key`; throws IoError "<file>: missing key 'key'".
  const NpyArray& at(const std::string& key) const;
  void set(const std::string& key, NpyArray a) { arrays_[key] = std::move(a); }
  /// Moves the array out (the key stays, empty); throws IoError like at(). For large arrays
  /// that the caller keeps (model weights), to avoid a copy.
  NpyArray take(const std::string& key);
  std::vector<std::string> keys() const;
  const std::string& path() const { return path_; }

  /// Checked accessors. `shape` is the expected shape, -1 meaning "any size"; `what` is the
  /// expected shape in words for messages ("(F,55,3)"). Any numeric dtype is accepted and
  /// converted; a wrong rank/size or a unicode array throws IoError naming file, key, expected
  /// and actual. The actual shape is written to `actual` when given.
  std::vector<float> floats(const std::string& key, const std::vector<int64_t>& shape,
                            const std::string& what, std::vector<int64_t>* actual = nullptr) const;
  std::vector<double> doubles(const std::string& key, const std::vector<int64_t>& shape,
                              const std::string& what, std::vector<int64_t>* actual = nullptr) const;
  std::vector<int64_t> ints(const std::string& key, const std::vector<int64_t>& shape,
                            const std::string& what, std::vector<int64_t>* actual = nullptr) const;
  /// A 0-d (or 1-element) unicode array as UTF-8.
  std::string string(const std::string& key) const;
  /// A 0-d (or 1-element) numeric array as double.
  double scalar(const std::string& key) const;

 private:
  std::string path_;
  std::map<std::string, NpyArray> arrays_;
};

}  // namespace imos::io

#endif  // IMOS_IO_NPZ_H_
