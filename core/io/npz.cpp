#include "io/npz.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zip.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "io/atomic_file.h"
#include "io/detail/npy_header.h"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "imos npz I/O keeps numeric data as little-endian bytes and assumes a little-endian host"
#endif

namespace imos::io {
namespace {

using detail::NpyHeader;

// Deflate cannot expand more than 1032:1, so a member that claims more is lying about its size.
constexpr uint64_t kMaxDeflateRatio = 1032;
constexpr uint64_t kSizeSlack = 1 << 16;
// Members get a fixed timestamp so that saving the same arrays twice gives the same bytes.
constexpr time_t kMemberMtime = 1577836800;  // 2020-01-01

std::string key_where(const std::string& file, const std::string& key) {
  return file + ": key '" + key + "'";
}

// ---- UTF-8 <-> UTF-32 -------------------------------------------------------------------------

void append_utf8(uint32_t cp, std::string* out) {
  if (cp < 0x80) {
    out->push_back(static_cast<char>(cp));
  } else if (cp < 0x800) {
    out->push_back(static_cast<char>(0xc0 | (cp >> 6)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3f)));
  } else if (cp < 0x10000) {
    out->push_back(static_cast<char>(0xe0 | (cp >> 12)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3f)));
  } else {
    out->push_back(static_cast<char>(0xf0 | (cp >> 18)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 12) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | ((cp >> 6) & 0x3f)));
    out->push_back(static_cast<char>(0x80 | (cp & 0x3f)));
  }
}

// Strict decoder: rejects overlong forms, surrogates and code points above U+10FFFF.
bool decode_utf8(const std::string& s, std::vector<uint32_t>* out) {
  out->clear();
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const size_t n = s.size();
  for (size_t i = 0; i < n;) {
    const unsigned char c = p[i];
    uint32_t cp;
    size_t len;
    if (c < 0x80) {
      cp = c;
      len = 1;
    } else if ((c & 0xe0) == 0xc0) {
      cp = c & 0x1f;
      len = 2;
    } else if ((c & 0xf0) == 0xe0) {
      cp = c & 0x0f;
      len = 3;
    } else if ((c & 0xf8) == 0xf0) {
      cp = c & 0x07;
      len = 4;
    } else
      return false;
    if (n - i < len) return false;
    for (size_t k = 1; k < len; ++k) {
      if ((p[i + k] & 0xc0) != 0x80) return false;
      cp = (cp << 6) | (p[i + k] & 0x3f);
    }
    static constexpr uint32_t kMinForLen[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMinForLen[len] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return false;
    out->push_back(cp);
    i += len;
  }
  return true;
}

// ---- npy data ----------------------------------------------------------------------------------

uint32_t load_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | static_cast<uint32_t>(p[1]) << 8 |
         static_cast<uint32_t>(p[2]) << 16 | static_cast<uint32_t>(p[3]) << 24;
}

// Visits every element in C order and hands over the index of the same element in Fortran
// (column-major) storage.
template <class F>
void for_each_fortran_index(const std::vector<int64_t>& shape, uint64_t numel, F&& f) {
  const size_t rank = shape.size();
  std::vector<uint64_t> stride(rank), index(rank, 0);
  uint64_t s = 1;
  for (size_t k = 0; k < rank; ++k) {
    stride[k] = s;
    s *= static_cast<uint64_t>(shape[k]);  // bounded by numel, already overflow-checked
  }
  uint64_t src = 0;
  for (uint64_t c = 0; c < numel; ++c) {
    f(c, src);
    for (size_t k = rank; k-- > 0;) {  // odometer, last axis fastest
      if (++index[k] < static_cast<uint64_t>(shape[k])) {
        src += stride[k];
        break;
      }
      src -= stride[k] * (index[k] - 1);
      index[k] = 0;
    }
  }
}

std::string decode_unicode(const uint8_t* p, uint64_t n, uint64_t element,
                           const std::string& where) {
  while (n > 0 && load_u32(p + 4 * (n - 1)) == 0) --n;  // numpy strips trailing NULs
  std::string s;
  for (uint64_t i = 0; i < n; ++i) {
    const uint32_t cp = load_u32(p + 4 * i);
    if (cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) {
      char hex[16];
      std::snprintf(hex, sizeof hex, "0x%X", cp);
      throw IoError(where + ": invalid unicode code point " + hex + " in element " +
                    std::to_string(element));
    }
    append_utf8(cp, &s);
  }
  return s;
}

// Turns the array data after the header into an NpyArray. `owned`, when given, is the buffer
// that `data` points into; C-order numeric data is then moved out of it instead of copied.
NpyArray decode_npy(const NpyHeader& h, const uint8_t* data, size_t size,
                    std::vector<uint8_t>* owned, const std::string& where) {
  const uint64_t avail = size - h.data_offset;
  if (avail < h.data_bytes) {
    throw IoError(where + ": truncated data (expected " + std::to_string(h.data_bytes) +
                  " bytes, got " + std::to_string(avail) + ")");
  }
  if (avail > h.data_bytes) {
    throw IoError(where + ": unexpected trailing data (expected " + std::to_string(h.data_bytes) +
                  " bytes, got " + std::to_string(avail) + ")");
  }
  NpyArray a;
  a.dtype = h.dtype;
  a.shape = h.shape;
  const uint8_t* src = data + h.data_offset;
  const bool reorder = h.fortran_order && h.shape.size() > 1 && h.numel > 1;

  if (h.dtype == DType::kUnicode) {
    a.strings.resize(h.numel);
    const uint64_t n = h.unicode_length;
    if (!reorder) {
      for (uint64_t i = 0; i < h.numel; ++i)
        a.strings[i] = decode_unicode(src + i * 4 * n, n, i, where);
    } else {
      for_each_fortran_index(h.shape, h.numel, [&](uint64_t c, uint64_t f) {
        a.strings[c] = decode_unicode(src + f * 4 * n, n, f, where);
      });
    }
    return a;
  }

  const size_t item = static_cast<size_t>(h.item_size);
  if (!reorder) {
    if (owned) {
      owned->erase(owned->begin(), owned->begin() + static_cast<ptrdiff_t>(h.data_offset));
      a.bytes = std::move(*owned);
    } else {
      a.bytes.assign(src, src + h.data_bytes);
    }
  } else {
    a.bytes.resize(h.data_bytes);
    uint8_t* dst = a.bytes.data();
    for_each_fortran_index(h.shape, h.numel, [&](uint64_t c, uint64_t f) {
      std::memcpy(dst + c * item, src + f * item, item);
    });
  }
  if (h.dtype == DType::kBool) {
    for (uint8_t& b : a.bytes) b = b != 0;  // numpy bools are 0/1; normalise anything else
  }
  return a;
}

NpyArray parse_npy_owned(std::vector<uint8_t>&& buf, const std::string& where) {
  const NpyHeader h = detail::parse_npy_header(buf.data(), buf.size(), where);
  return decode_npy(h, buf.data(), buf.size(), &buf, where);
}

std::vector<uint8_t> serialize_npy_checked(const NpyArray& a, const std::string& where) {
  bool has_zero = false;
  for (int64_t d : a.shape) {
    if (d < 0) throw IoError(where + ": negative dimension in shape " + a.describe());
    has_zero = has_zero || d == 0;
  }
  uint64_t numel = has_zero ? 0 : 1;
  for (int64_t d : a.shape) {
    if (has_zero) break;
    if (__builtin_mul_overflow(numel, static_cast<uint64_t>(d), &numel)) {
      throw IoError(where + ": shape " + a.describe() + " is too large");
    }
  }
  if (a.dtype == DType::kUnicode) {
    if (a.strings.size() != numel) {
      throw IoError(where + ": " + a.describe() + " holds " + std::to_string(a.strings.size()) +
                    " strings");
    }
    std::vector<std::vector<uint32_t>> units(a.strings.size());
    uint64_t width = 1;  // numpy never writes '<U0'
    for (size_t i = 0; i < a.strings.size(); ++i) {
      if (!decode_utf8(a.strings[i], &units[i])) {
        throw IoError(where + ": element " + std::to_string(i) + " is not valid UTF-8");
      }
      width = std::max<uint64_t>(width, units[i].size());
    }
    std::vector<uint8_t> out =
        detail::format_npy_header(detail::npy_descr(DType::kUnicode, width), a.shape);
    const size_t start = out.size();
    out.resize(start + numel * width * 4, 0);
    for (size_t i = 0; i < units.size(); ++i) {
      uint8_t* p = out.data() + start + i * width * 4;
      for (uint32_t cp : units[i]) {
        for (int b = 0; b < 4; ++b) *p++ = static_cast<uint8_t>(cp >> (8 * b));
      }
    }
    return out;
  }
  const uint64_t item = static_cast<uint64_t>(dtype_size(a.dtype));
  if (item == 0 || a.bytes.size() / item != numel || a.bytes.size() % item != 0) {
    throw IoError(where + ": " + a.describe() + " holds " + std::to_string(a.bytes.size()) +
                  " bytes, expected " + std::to_string(numel) + " x " + std::to_string(item));
  }
  std::vector<uint8_t> out = detail::format_npy_header(detail::npy_descr(a.dtype, 0), a.shape);
  out.insert(out.end(), a.bytes.begin(), a.bytes.end());
  return out;
}

// ---- conversions -------------------------------------------------------------------------------

// Float to integer conversion of NaN or out-of-range values is undefined: saturate instead.
template <class T, class S>
T convert(S v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v != S(0);
  } else if constexpr (std::is_floating_point_v<S> && std::is_integral_v<T>) {
    if (std::isnan(v)) return T(0);
    if (v <= static_cast<S>(std::numeric_limits<T>::min())) return std::numeric_limits<T>::min();
    if (v >= static_cast<S>(std::numeric_limits<T>::max())) return std::numeric_limits<T>::max();
    return static_cast<T>(v);
  } else {
    return static_cast<T>(v);
  }
}

template <class T, class S>
void convert_all(const std::vector<uint8_t>& bytes, std::vector<T>* out) {
  const size_t n = bytes.size() / sizeof(S);
  out->resize(n);
  if constexpr (std::is_same_v<T, S>) {  // the common case (float32 read as float): one copy
    if (n) std::memcpy(out->data(), bytes.data(), n * sizeof(S));
    return;
  }
  for (size_t i = 0; i < n; ++i) {
    S v;
    std::memcpy(&v, bytes.data() + i * sizeof(S), sizeof(S));
    (*out)[i] = convert<T>(v);
  }
}

template <class D>
NpyArray make_numeric(DType t, std::vector<int64_t> shape, const D* data) {
  NpyArray a;
  a.dtype = t;
  a.shape = std::move(shape);
  const int64_t n = a.numel();
  if (n < 0) throw std::invalid_argument("NpyArray: negative dimension in " + a.describe());
  if (n > 0 && data == nullptr)
    throw std::invalid_argument("NpyArray: null data for " + a.describe());
  a.bytes.resize(static_cast<size_t>(n) * sizeof(D));
  if (n > 0) std::memcpy(a.bytes.data(), data, a.bytes.size());
  return a;
}

// ---- zip ---------------------------------------------------------------------------------------

struct ZipFileCloser {
  void operator()(zip_file_t* f) const { zip_fclose(f); }
};
struct ZipDiscarder {
  void operator()(zip_t* z) const { zip_discard(z); }
};
using ZipPtr = std::unique_ptr<zip_t, ZipDiscarder>;

std::string zip_error_text(int code) {
  zip_error_t e;
  zip_error_init_with_code(&e, code);
  std::string s = zip_error_strerror(&e);
  zip_error_fini(&e);
  return s;
}

std::string open_error(const std::string& name, zip_error_t* e) {
  if (zip_error_code_zip(e) == ZIP_ER_NOZIP) return name + ": not an npz (zip) archive";
  return name + ": cannot open npz archive (" + zip_error_strerror(e) + ")";
}

// A plain .npy passed where an .npz is expected is an easy mistake; say so.
void refuse_npy(const uint8_t* head, size_t n, const std::string& name) {
  if (n >= 6 && std::memcmp(head, "\x93NUMPY", 6) == 0) {
    throw IoError(name + ": is an .npy array, not an .npz archive");
  }
}

std::map<std::string, NpyArray> read_members(zip_t* za, uint64_t archive_size,
                                             const std::string& name) {
  std::map<std::string, NpyArray> arrays;
  const zip_int64_t count = zip_get_num_entries(za, 0);
  if (count < 0) throw IoError(name + ": cannot list the archive (" + zip_strerror(za) + ")");
  // Members may share compressed bytes (overlapping "zip bombs"); cap the total expansion too.
  uint64_t budget = archive_size > std::numeric_limits<uint64_t>::max() / kMaxDeflateRatio / 2
                        ? std::numeric_limits<uint64_t>::max()
                        : archive_size * kMaxDeflateRatio + kSizeSlack;
  for (zip_int64_t i = 0; i < count; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(za, static_cast<zip_uint64_t>(i), 0, &st) != 0) {
      throw IoError(name + ": cannot read archive entry " + std::to_string(i) + " (" +
                    zip_strerror(za) + ")");
    }
    constexpr zip_uint64_t kNeeded =
        ZIP_STAT_NAME | ZIP_STAT_SIZE | ZIP_STAT_COMP_SIZE | ZIP_STAT_COMP_METHOD;
    if ((st.valid & kNeeded) != kNeeded || st.name == nullptr) {
      throw IoError(name + ": archive entry " + std::to_string(i) + " is incomplete");
    }
    std::string member = st.name;
    if (!member.empty() && member.back() == '/' && st.size == 0) continue;  // directory
    std::string key = member;
    if (key.size() >= 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    const std::string where = key_where(name, key);
    if (arrays.count(key)) throw IoError(where + ": duplicate key");
    if ((st.valid & ZIP_STAT_ENCRYPTION_METHOD) && st.encryption_method != ZIP_EM_NONE) {
      throw IoError(where + ": encrypted members are not supported");
    }
    if (st.comp_method != ZIP_CM_STORE && st.comp_method != ZIP_CM_DEFLATE) {
      throw IoError(where + ": unsupported compression method " + std::to_string(st.comp_method) +
                    " (only stored and deflated members are read)");
    }
    // The sizes in the directory are untrusted: check them before allocating anything.
    if (st.comp_size > archive_size) {
      throw IoError(where + ": corrupt archive (member claims " + std::to_string(st.comp_size) +
                    " compressed bytes, file has " + std::to_string(archive_size) + ")");
    }
    const uint64_t limit = st.comp_method == ZIP_CM_STORE
                               ? st.comp_size
                               : st.comp_size * kMaxDeflateRatio + kSizeSlack;
    if (st.size > limit || st.size > budget) {
      throw IoError(where + ": corrupt archive (member claims " + std::to_string(st.size) +
                    " bytes from " + std::to_string(st.comp_size) + " compressed bytes)");
    }
    budget -= st.size;

    std::unique_ptr<zip_file_t, ZipFileCloser> zf(
        zip_fopen_index(za, static_cast<zip_uint64_t>(i), 0));
    if (!zf) throw IoError(where + ": cannot open member (" + zip_strerror(za) + ")");
    std::vector<uint8_t> buf(static_cast<size_t>(st.size));
    uint64_t got = 0;
    while (got < st.size) {
      const zip_int64_t r = zip_fread(zf.get(), buf.data() + got, st.size - got);
      if (r < 0)
        throw IoError(where + ": corrupt member data (" + zip_file_strerror(zf.get()) + ")");
      if (r == 0) break;
      got += static_cast<uint64_t>(r);
    }
    if (got < st.size) {
      throw IoError(where + ": truncated member (expected " + std::to_string(st.size) +
                    " bytes, got " + std::to_string(got) + ")");
    }
    // Reading past the end makes libzip verify the CRC and that nothing follows.
    uint8_t extra;
    const zip_int64_t r = zip_fread(zf.get(), &extra, 1);
    if (r < 0) throw IoError(where + ": corrupt member data (" + zip_file_strerror(zf.get()) + ")");
    if (r > 0) {
      throw IoError(where + ": corrupt member data (more than the declared " +
                    std::to_string(st.size) + " bytes)");
    }
    zf.reset();
    arrays.emplace(key, parse_npy_owned(std::move(buf), where));
  }
  return arrays;
}

// Builds the whole archive in memory, so nothing touches the disk until it is complete.
std::vector<uint8_t> build_zip(
    const std::vector<std::pair<std::string, std::vector<uint8_t>>>& members, bool compress,
    const std::string& path) {
  if (members.empty()) {
    // libzip writes nothing for an empty archive; numpy writes the bare end-of-directory record.
    std::vector<uint8_t> eocd(22, 0);
    std::memcpy(eocd.data(), "PK\x05\x06", 4);
    return eocd;
  }
  zip_error_t ze;
  zip_error_init(&ze);
  zip_source_t* out = zip_source_buffer_create(nullptr, 0, 0, &ze);
  if (!out) {
    std::string msg = path + ": cannot create archive (" + zip_error_strerror(&ze) + ")";
    zip_error_fini(&ze);
    throw IoError(msg);
  }
  ZipPtr za(zip_open_from_source(out, ZIP_TRUNCATE, &ze));
  if (!za) {
    zip_source_free(out);
    std::string msg = path + ": cannot create archive (" + zip_error_strerror(&ze) + ")";
    zip_error_fini(&ze);
    throw IoError(msg);
  }
  zip_error_fini(&ze);
  zip_source_keep(out);  // we read the finished archive out of it after zip_close
  auto fail = [&](const std::string& what) {
    const std::string msg = path + ": " + what + " (" + zip_strerror(za.get()) + ")";
    za.reset();
    zip_source_free(out);
    throw IoError(msg);
  };
  for (const auto& [member, data] : members) {
    zip_source_t* s = zip_source_buffer(za.get(), data.data(), data.size(), 0);
    if (!s) fail("cannot add '" + member + "'");
    const zip_int64_t idx = zip_file_add(za.get(), member.c_str(), s, ZIP_FL_ENC_UTF_8);
    if (idx < 0) {
      zip_source_free(s);
      fail("cannot add '" + member + "'");
    }
    const auto u = static_cast<zip_uint64_t>(idx);
    if (zip_set_file_compression(za.get(), u, compress ? ZIP_CM_DEFLATE : ZIP_CM_STORE, 0) != 0 ||
        zip_file_set_mtime(za.get(), u, kMemberMtime, 0) != 0) {
      fail("cannot add '" + member + "'");
    }
  }
  if (zip_close(za.get()) != 0) fail("cannot write archive");
  za.release();  // zip_close freed it

  std::vector<uint8_t> bytes;
  zip_stat_t st;
  zip_stat_init(&st);
  bool ok =
      zip_source_stat(out, &st) == 0 && (st.valid & ZIP_STAT_SIZE) && zip_source_open(out) == 0;
  if (ok) {
    bytes.resize(static_cast<size_t>(st.size));
    uint64_t got = 0;
    while (ok && got < st.size) {
      const zip_int64_t r = zip_source_read(out, bytes.data() + got, st.size - got);
      ok = r > 0;
      if (ok) got += static_cast<uint64_t>(r);
    }
    zip_source_close(out);
  }
  zip_source_free(out);
  if (!ok)
    throw IoError(path + ": cannot write archive (reading back the in-memory archive failed)");
  return bytes;
}

std::string errno_text(int e) { return std::strerror(e); }

std::string file_label(const std::string& path) { return path.empty() ? "<unsaved npz>" : path; }

bool shape_matches(const std::vector<int64_t>& got, const std::vector<int64_t>& want) {
  if (got.size() != want.size()) return false;
  for (size_t i = 0; i < got.size(); ++i) {
    if (want[i] != -1 && want[i] != got[i]) return false;
  }
  return true;
}

template <class T>
std::vector<T> checked_values(const Npz& npz, const std::string& key,
                              const std::vector<int64_t>& shape, const std::string& what,
                              std::vector<int64_t>* actual) {
  const NpyArray& a = npz.at(key);
  if (actual) *actual = a.shape;
  if (a.dtype == DType::kUnicode || !shape_matches(a.shape, shape)) {
    throw IoError(key_where(file_label(npz.path()), key) + ": expected " + what +
                  (a.dtype == DType::kUnicode ? " numeric" : "") + ", got " + a.describe());
  }
  return a.to_vector<T>();
}

}  // namespace

// ---- dtype / NpyArray --------------------------------------------------------------------------

std::string dtype_name(DType t) {
  switch (t) {
    case DType::kBool:
      return "bool";
    case DType::kInt8:
      return "int8";
    case DType::kInt16:
      return "int16";
    case DType::kInt32:
      return "int32";
    case DType::kInt64:
      return "int64";
    case DType::kUInt8:
      return "uint8";
    case DType::kUInt16:
      return "uint16";
    case DType::kUInt32:
      return "uint32";
    case DType::kUInt64:
      return "uint64";
    case DType::kFloat32:
      return "float32";
    case DType::kFloat64:
      return "float64";
    case DType::kUnicode:
      return "unicode";
  }
  return "unknown";
}

int dtype_size(DType t) {
  switch (t) {
    case DType::kBool:
    case DType::kInt8:
    case DType::kUInt8:
      return 1;
    case DType::kInt16:
    case DType::kUInt16:
      return 2;
    case DType::kInt32:
    case DType::kUInt32:
    case DType::kFloat32:
      return 4;
    case DType::kInt64:
    case DType::kUInt64:
    case DType::kFloat64:
      return 8;
    case DType::kUnicode:
      return 0;
  }
  return 0;
}

int64_t NpyArray::numel() const {
  // A zero anywhere wins, even after dimensions whose product alone would overflow: (2^62,4,0).
  for (int64_t d : shape) {
    if (d == 0) return 0;
  }
  int64_t n = 1;
  for (int64_t d : shape) {
    if (__builtin_mul_overflow(n, d, &n)) {
      throw std::overflow_error("NpyArray: shape " + describe() + " has too many elements");
    }
  }
  return n;
}

std::string NpyArray::describe() const {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) s += ",";
    s += std::to_string(shape[i]);
  }
  s += shape.size() == 1 ? ",)" : ")";
  return s + " " + dtype_name(dtype);
}

template <class T>
std::vector<T> NpyArray::to_vector() const {
  std::vector<T> out;
  switch (dtype) {
    case DType::kBool:  // read as bytes: a bool object holding 2 would be undefined behaviour
      out.reserve(bytes.size());
      for (uint8_t b : bytes) out.push_back(static_cast<T>(b != 0));
      break;
    case DType::kInt8:
      convert_all<T, int8_t>(bytes, &out);
      break;
    case DType::kInt16:
      convert_all<T, int16_t>(bytes, &out);
      break;
    case DType::kInt32:
      convert_all<T, int32_t>(bytes, &out);
      break;
    case DType::kInt64:
      convert_all<T, int64_t>(bytes, &out);
      break;
    case DType::kUInt8:
      convert_all<T, uint8_t>(bytes, &out);
      break;
    case DType::kUInt16:
      convert_all<T, uint16_t>(bytes, &out);
      break;
    case DType::kUInt32:
      convert_all<T, uint32_t>(bytes, &out);
      break;
    case DType::kUInt64:
      convert_all<T, uint64_t>(bytes, &out);
      break;
    case DType::kFloat32:
      convert_all<T, float>(bytes, &out);
      break;
    case DType::kFloat64:
      convert_all<T, double>(bytes, &out);
      break;
    case DType::kUnicode:
      throw std::logic_error("NpyArray::to_vector: unicode array " + describe());
  }
  return out;
}

template std::vector<float> NpyArray::to_vector<float>() const;
template std::vector<double> NpyArray::to_vector<double>() const;
template std::vector<bool> NpyArray::to_vector<bool>() const;
template std::vector<int8_t> NpyArray::to_vector<int8_t>() const;
template std::vector<int16_t> NpyArray::to_vector<int16_t>() const;
template std::vector<int32_t> NpyArray::to_vector<int32_t>() const;
template std::vector<int64_t> NpyArray::to_vector<int64_t>() const;
template std::vector<uint8_t> NpyArray::to_vector<uint8_t>() const;
template std::vector<uint16_t> NpyArray::to_vector<uint16_t>() const;
template std::vector<uint32_t> NpyArray::to_vector<uint32_t>() const;
template std::vector<uint64_t> NpyArray::to_vector<uint64_t>() const;

NpyArray NpyArray::from_float32(std::vector<int64_t> shape, const float* data) {
  return make_numeric(DType::kFloat32, std::move(shape), data);
}
NpyArray NpyArray::from_float64(std::vector<int64_t> shape, const double* data) {
  return make_numeric(DType::kFloat64, std::move(shape), data);
}
NpyArray NpyArray::from_int32(std::vector<int64_t> shape, const int32_t* data) {
  return make_numeric(DType::kInt32, std::move(shape), data);
}
NpyArray NpyArray::from_int64(std::vector<int64_t> shape, const int64_t* data) {
  return make_numeric(DType::kInt64, std::move(shape), data);
}
NpyArray NpyArray::from_uint8(std::vector<int64_t> shape, const uint8_t* data) {
  return make_numeric(DType::kUInt8, std::move(shape), data);
}
NpyArray NpyArray::from_bool(std::vector<int64_t> shape, const bool* data) {
  NpyArray a = make_numeric(DType::kBool, std::move(shape), data);
  for (uint8_t& b : a.bytes) b = b != 0;
  return a;
}
NpyArray NpyArray::from_string(const std::string& utf8) { return from_strings({}, {utf8}); }
NpyArray NpyArray::from_strings(std::vector<int64_t> shape, std::vector<std::string> utf8) {
  NpyArray a;
  a.dtype = DType::kUnicode;
  a.shape = std::move(shape);
  const int64_t n = a.numel();
  if (n < 0 || static_cast<uint64_t>(n) != utf8.size()) {
    throw std::invalid_argument("NpyArray::from_strings: " + std::to_string(utf8.size()) +
                                " strings for shape " + a.describe());
  }
  a.strings = std::move(utf8);
  return a;
}

// ---- npy ---------------------------------------------------------------------------------------

NpyArray parse_npy(const uint8_t* data, size_t size, const std::string& where) {
  const NpyHeader h = detail::parse_npy_header(data, size, where);
  return decode_npy(h, data, size, nullptr, where);
}

std::vector<uint8_t> serialize_npy(const NpyArray& a) { return serialize_npy_checked(a, "npy"); }

// ---- Npz ---------------------------------------------------------------------------------------

Npz Npz::load(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) != 0) {
    throw IoError(path + ": cannot open (" + errno_text(errno) + ")");
  }
  if (S_ISDIR(st.st_mode)) throw IoError(path + ": is a directory, not an npz archive");
  if (st.st_size == 0) throw IoError(path + ": empty file, not an npz archive");
  if (FILE* f = std::fopen(path.c_str(), "rb")) {
    uint8_t head[6];
    const size_t n = std::fread(head, 1, sizeof head, f);
    std::fclose(f);
    refuse_npy(head, n, path);
  }
  int code = 0;
  ZipPtr za(zip_open(path.c_str(), ZIP_RDONLY, &code));
  if (!za) {
    if (code == ZIP_ER_NOZIP) throw IoError(path + ": not an npz (zip) archive");
    throw IoError(path + ": cannot open npz archive (" + zip_error_text(code) + ")");
  }
  Npz npz;
  npz.path_ = path;
  npz.arrays_ = read_members(za.get(), static_cast<uint64_t>(st.st_size), path);
  return npz;
}

Npz Npz::load_from_memory(const uint8_t* data, size_t size, const std::string& name) {
  if (size == 0) throw IoError(name + ": empty file, not an npz archive");  // libzip: empty zip
  refuse_npy(data, size, name);
  zip_error_t ze;
  zip_error_init(&ze);
  zip_source_t* src = zip_source_buffer_create(data, size, 0, &ze);
  if (!src) {
    const std::string msg = open_error(name, &ze);
    zip_error_fini(&ze);
    throw IoError(msg);
  }
  ZipPtr za(zip_open_from_source(src, ZIP_RDONLY, &ze));
  if (!za) {
    zip_source_free(src);
    const std::string msg = open_error(name, &ze);
    zip_error_fini(&ze);
    throw IoError(msg);
  }
  zip_error_fini(&ze);
  Npz npz;
  npz.path_ = name;
  npz.arrays_ = read_members(za.get(), size, name);
  return npz;
}

void Npz::save(const std::string& path, bool compress) const {
  // Serialise and zip everything first: any error is thrown before the disk is touched.
  std::vector<std::pair<std::string, std::vector<uint8_t>>> members;
  members.reserve(arrays_.size());
  for (const auto& [key, a] : arrays_) {
    members.emplace_back(key + ".npy", serialize_npy_checked(a, key_where(path, key)));
  }
  {
    const std::vector<uint8_t> zip = build_zip(members, compress, path);
    write_file_atomically(path, zip.data(), zip.size());
  }
}

const NpyArray& Npz::at(const std::string& key) const {
  auto it = arrays_.find(key);
  if (it == arrays_.end()) throw IoError(file_label(path_) + ": missing key '" + key + "'");
  return it->second;
}

NpyArray Npz::take(const std::string& key) {
  at(key);
  return std::move(arrays_[key]);
}

std::vector<std::string> Npz::keys() const {
  std::vector<std::string> k;
  k.reserve(arrays_.size());
  for (const auto& kv : arrays_) k.push_back(kv.first);
  return k;
}

std::vector<float> Npz::floats(const std::string& key, const std::vector<int64_t>& shape,
                               const std::string& what, std::vector<int64_t>* actual) const {
  return checked_values<float>(*this, key, shape, what, actual);
}

std::vector<double> Npz::doubles(const std::string& key, const std::vector<int64_t>& shape,
                                 const std::string& what, std::vector<int64_t>* actual) const {
  return checked_values<double>(*this, key, shape, what, actual);
}

std::vector<int64_t> Npz::ints(const std::string& key, const std::vector<int64_t>& shape,
                               const std::string& what, std::vector<int64_t>* actual) const {
  return checked_values<int64_t>(*this, key, shape, what, actual);
}

std::string Npz::string(const std::string& key) const {
  const NpyArray& a = at(key);
  if (a.dtype != DType::kUnicode || a.strings.size() != 1) {
    throw IoError(key_where(file_label(path_), key) + ": expected a string, got " + a.describe());
  }
  return a.strings[0];
}

double Npz::scalar(const std::string& key) const {
  const NpyArray& a = at(key);
  if (a.dtype == DType::kUnicode || a.numel() != 1) {
    throw IoError(key_where(file_label(path_), key) + ": expected a scalar, got " + a.describe());
  }
  return a.to_vector<double>()[0];
}

}  // namespace imos::io
