// Tests for io/npz.h against the frozen fixtures in tests/data/npz (written by
// tools/make_npz_fixtures.py; the golden values below repeat the ones in that script).
#include "io/npz.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "support/error_of.h"

namespace imos::io {
namespace {

namespace fs = std::filesystem;

std::string fixture(const std::string& name) {
  return std::string(IMOS_TEST_DATA_DIR) + "/npz/" + name;
}

std::vector<uint8_t> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(f), {});
}

void write_bytes(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

// The IoError message `f` throws; a test failure if it throws nothing or something else.
std::string io_error(const std::function<void()>& f) { return testing_support::error_of<IoError>(f); }

// A fresh directory, removed with everything in it at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string templ = (fs::temp_directory_path() / "imos_npz_test_XXXXXX").string();
    path_ = ::mkdtemp(templ.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  const std::string& path() const { return path_; }
  std::set<std::string> entries() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.insert(e.path().filename().string());
    return names;
  }

 private:
  std::string path_;
};

bool python_has_numpy() {
  static const bool ok = std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") == 0;
  return ok;
}

// Runs a Python snippet with /usr/bin/python3; true when it exits with status 0.
bool run_python(const TempDir& dir, const std::string& code) {
  const std::string script = dir.file("check.py");
  std::ofstream(script) << code;
  const int status = std::system(("/usr/bin/python3 " + script).c_str());
  return status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

void expect_same(const NpyArray& a, const NpyArray& b, const std::string& key) {
  EXPECT_EQ(a.dtype, b.dtype) << key;
  EXPECT_EQ(a.shape, b.shape) << key;
  EXPECT_EQ(a.bytes, b.bytes) << key;
  EXPECT_EQ(a.strings, b.strings) << key;
}

// An npy buffer with the header text given verbatim (format 1.0).
std::vector<uint8_t> npy_with_header(const std::string& header,
                                     const std::vector<uint8_t>& data = {}, uint8_t major = 1) {
  std::vector<uint8_t> out = {0x93, 'N', 'U', 'M', 'P', 'Y', major, 0};
  const size_t n = header.size();
  out.push_back(static_cast<uint8_t>(n & 0xff));
  out.push_back(static_cast<uint8_t>((n >> 8) & 0xff));
  if (major >= 2) {
    out.push_back(static_cast<uint8_t>((n >> 16) & 0xff));
    out.push_back(static_cast<uint8_t>((n >> 24) & 0xff));
  }
  out.insert(out.end(), header.begin(), header.end());
  out.insert(out.end(), data.begin(), data.end());
  return out;
}

std::string npy_error(const std::vector<uint8_t>& buf) {
  return io_error([&] { parse_npy(buf.data(), buf.size(), "x.npy: key 'k'"); });
}

// ---- golden values ------------------------------------------------------------------------------

class GoldenTest : public ::testing::TestWithParam<const char*> {};

TEST_P(GoldenTest, EveryDtypeAndLayout) {
  const std::string path = fixture(GetParam());
  const Npz npz = Npz::load(path);
  EXPECT_EQ(npz.path(), path);
  EXPECT_EQ(npz.keys().size(), 21u);

  const NpyArray& b = npz.at("b");
  EXPECT_EQ(b.dtype, DType::kBool);
  EXPECT_EQ(b.shape, (std::vector<int64_t>{4}));
  EXPECT_EQ(b.to_vector<uint8_t>(), (std::vector<uint8_t>{1, 0, 1, 1}));
  EXPECT_EQ(b.to_vector<bool>(), (std::vector<bool>{true, false, true, true}));

  EXPECT_EQ(npz.at("i1").dtype, DType::kInt8);
  EXPECT_EQ(npz.at("i1").to_vector<int8_t>(), (std::vector<int8_t>{-128, -1, 0, 127}));
  EXPECT_EQ(npz.at("i2").dtype, DType::kInt16);
  EXPECT_EQ(npz.at("i2").to_vector<int16_t>(), (std::vector<int16_t>{-32768, -1, 0, 32767}));
  EXPECT_EQ(npz.at("i4").dtype, DType::kInt32);
  EXPECT_EQ(npz.at("i4").to_vector<int32_t>(),
            (std::vector<int32_t>{std::numeric_limits<int32_t>::min(), -1, 0,
                                  std::numeric_limits<int32_t>::max()}));
  EXPECT_EQ(npz.at("i8").dtype, DType::kInt64);
  EXPECT_EQ(npz.ints("i8", {4}, "(4)"),
            (std::vector<int64_t>{std::numeric_limits<int64_t>::min(), -1, 0,
                                  std::numeric_limits<int64_t>::max()}));
  EXPECT_EQ(npz.at("u1").dtype, DType::kUInt8);
  EXPECT_EQ(npz.at("u1").to_vector<uint8_t>(), (std::vector<uint8_t>{0, 1, 128, 255}));
  EXPECT_EQ(npz.at("u2").dtype, DType::kUInt16);
  EXPECT_EQ(npz.at("u2").to_vector<uint16_t>(), (std::vector<uint16_t>{0, 1, 32768, 65535}));
  EXPECT_EQ(npz.at("u4").dtype, DType::kUInt32);
  EXPECT_EQ(npz.at("u4").to_vector<uint32_t>(),
            (std::vector<uint32_t>{0, 1, 2147483648u, 4294967295u}));
  EXPECT_EQ(npz.at("u8").dtype, DType::kUInt64);
  EXPECT_EQ(npz.at("u8").to_vector<uint64_t>(),
            (std::vector<uint64_t>{0, 1, 1ull << 63, std::numeric_limits<uint64_t>::max()}));

  std::vector<int64_t> actual;
  const std::vector<float> f4 = npz.floats("f4", {3, 4}, "(3,4)", &actual);
  EXPECT_EQ(actual, (std::vector<int64_t>{3, 4}));
  ASSERT_EQ(f4.size(), 12u);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(f4[i], i * 0.5f - 1.0f) << i;
  EXPECT_EQ(npz.at("f4").dtype, DType::kFloat32);

  const std::vector<double> f8 = npz.doubles("f8", {2, 3, 4}, "(2,3,4)");
  ASSERT_EQ(f8.size(), 24u);
  for (int i = 0; i < 24; ++i) EXPECT_EQ(f8[i], i * 0.25 - 2.0) << i;
  EXPECT_EQ(npz.at("f8").dtype, DType::kFloat64);

  const std::vector<float> special = npz.floats("f4_special", {4}, "(4)");
  EXPECT_TRUE(std::isinf(special[0]) && special[0] > 0);
  EXPECT_TRUE(std::isinf(special[1]) && special[1] < 0);
  EXPECT_TRUE(std::isnan(special[2]));
  EXPECT_TRUE(special[3] == 0.0f && std::signbit(special[3]));

  EXPECT_TRUE(npz.at("scalar").shape.empty());
  EXPECT_EQ(npz.at("scalar").numel(), 1);
  EXPECT_EQ(npz.at("scalar").dtype, DType::kFloat64);
  EXPECT_EQ(npz.scalar("scalar"), 3.25);
  EXPECT_EQ(npz.scalar("scalar_int"), -7.0);
  EXPECT_EQ(npz.doubles("scalar", {}, "()"), (std::vector<double>{3.25}));

  EXPECT_EQ(npz.at("empty").shape, (std::vector<int64_t>{0, 3}));
  EXPECT_EQ(npz.at("empty").numel(), 0);
  EXPECT_TRUE(npz.at("empty").bytes.empty());

  // Fortran order is transposed on read: the C-order values are arange.
  const std::vector<double> fortran = npz.doubles("fortran_f8", {2, 3, 4}, "(2,3,4)");
  for (int i = 0; i < 24; ++i) EXPECT_EQ(fortran[i], i) << i;
  EXPECT_EQ(npz.ints("fortran_i4", {2, 3}, "(2,3)"), (std::vector<int64_t>{0, 1, 2, 3, 4, 5}));

  EXPECT_EQ(npz.string("text"), "SMPL-X neutral body");
  EXPECT_EQ(npz.at("text").dtype, DType::kUnicode);
  EXPECT_TRUE(npz.at("text").shape.empty());
  EXPECT_EQ(npz.string("empty_text"), "");
  const NpyArray& names = npz.at("names");
  EXPECT_EQ(names.shape, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(names.strings, (std::vector<std::string>{"pelvis", "left_hip", "right_hip", "spine1",
                                                     "日本語", "🎉emoji"}));
  EXPECT_EQ(npz.at("names_fortran").strings, (std::vector<std::string>{"a", "bb", "ccc", "dé"}));
}

INSTANTIATE_TEST_SUITE_P(StoredAndDeflated, GoldenTest,
                         ::testing::Values("dtypes_stored.npz", "dtypes_deflated.npz"));

TEST(NpzTest, LoadFromMemoryMatchesLoad) {
  for (const char* name : {"dtypes_stored.npz", "dtypes_deflated.npz"}) {
    const Npz a = Npz::load(fixture(name));
    const std::vector<uint8_t> bytes = read_bytes(fixture(name));
    const Npz b = Npz::load_from_memory(bytes.data(), bytes.size(), "mem.npz");
    EXPECT_EQ(b.path(), "mem.npz");
    ASSERT_EQ(a.keys(), b.keys());
    for (const std::string& k : a.keys()) expect_same(a.at(k), b.at(k), k);
  }
}

TEST(NpzTest, HandWrittenHeaderVersions) {
  const Npz v2 = Npz::load(fixture("v2_header.npz"));
  EXPECT_EQ(v2.floats("weights", {2, 2}, "(2,2)"), (std::vector<float>{1.5f, -2.5f, 3.5f, -4.5f}));
  const Npz v3 = Npz::load(fixture("v3_header.npz"));
  EXPECT_EQ(v3.at("names").strings, (std::vector<std::string>{"ab", "é", "中文"}));
  const Npz py2 = Npz::load(fixture("py2_header.npz"));  // "(3L,)", no padding
  EXPECT_EQ(py2.ints("ids", {3}, "(3)"), (std::vector<int64_t>{7, 8, 9}));
}

TEST(NpyTest, ParseAndSerializeMatchNumpyBytes) {
  const std::vector<uint8_t> f32 = read_bytes(fixture("f32_2x3.npy"));
  const NpyArray a = parse_npy(f32.data(), f32.size(), "f32_2x3.npy");
  EXPECT_EQ(a.describe(), "(2,3) float32");
  EXPECT_EQ(a.to_vector<float>(), (std::vector<float>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(serialize_npy(a), f32);

  const std::vector<uint8_t> uni = read_bytes(fixture("unicode.npy"));
  const NpyArray u = parse_npy(uni.data(), uni.size(), "unicode.npy");
  EXPECT_EQ(u.strings, (std::vector<std::string>{"a", "héllo"}));
  EXPECT_EQ(serialize_npy(u), uni);
}

// ---- round trips --------------------------------------------------------------------------------

constexpr double kPi = 3.141592653589793;

Npz sample_npz() {
  Npz npz;
  const std::vector<float> f = {0.5f, -1.25f, 3.0f, 1e-30f, -0.0f, 65504.0f};
  npz.set("f32", NpyArray::from_float32({2, 3}, f.data()));
  const std::vector<double> d = {kPi, -2.718281828459045, 1e300, -1e-300};
  npz.set("f64", NpyArray::from_float64({2, 1, 2}, d.data()));
  const std::vector<int32_t> i32 = {std::numeric_limits<int32_t>::min(), 0, 42};
  npz.set("i32", NpyArray::from_int32({3}, i32.data()));
  const std::vector<int64_t> i64 = {std::numeric_limits<int64_t>::max(), -5};
  npz.set("i64", NpyArray::from_int64({2}, i64.data()));
  const std::vector<uint8_t> u8 = {0, 255, 7};
  npz.set("u8", NpyArray::from_uint8({3, 1}, u8.data()));
  const bool bools[] = {true, false, false, true};
  npz.set("flags", NpyArray::from_bool({2, 2}, bools));
  npz.set("scalar", NpyArray::from_float64({}, &kPi));
  npz.set("empty", NpyArray::from_float32({0, 55, 3}, nullptr));
  npz.set("name", NpyArray::from_string("neutral — Ünïcödé 🎉"));
  npz.set("joints", NpyArray::from_strings({3}, {"pelvis", "", "左手"}));
  for (DType t : {DType::kInt8, DType::kInt16, DType::kUInt16, DType::kUInt32, DType::kUInt64}) {
    NpyArray a;
    a.dtype = t;
    a.shape = {2};
    a.bytes.resize(2 * static_cast<size_t>(dtype_size(t)), 0xff);
    a.bytes[0] = 1;
    npz.set("raw_" + dtype_name(t), a);
  }
  // Large and compressible, so that deflate visibly does something.
  std::vector<float> ramp(30000);
  for (size_t i = 0; i < ramp.size(); ++i) ramp[i] = static_cast<float>(i % 100);
  npz.set("ramp", NpyArray::from_float32({10000, 3}, ramp.data()));
  return npz;
}

class RoundTripTest : public ::testing::TestWithParam<bool> {};

TEST_P(RoundTripTest, SaveThenLoadGivesTheSameArrays) {
  const bool compress = GetParam();
  TempDir dir;
  const Npz npz = sample_npz();
  const std::string path = dir.file("out.npz");
  npz.save(path, compress);
  EXPECT_EQ(dir.entries(), (std::set<std::string>{"out.npz"}));  // no temporary left behind
  const Npz back = Npz::load(path);
  ASSERT_EQ(back.keys(), npz.keys());
  for (const std::string& k : npz.keys()) expect_same(back.at(k), npz.at(k), k);
  EXPECT_EQ(back.string("name"), "neutral — Ünïcödé 🎉");

  // Deterministic bytes; deflate smaller than stored.
  npz.save(dir.file("again.npz"), compress);
  EXPECT_EQ(read_bytes(path), read_bytes(dir.file("again.npz")));
  npz.save(dir.file("other.npz"), !compress);
  const size_t size = read_bytes(path).size(), other = read_bytes(dir.file("other.npz")).size();
  if (compress)
    EXPECT_LT(size, other / 4);
  else
    EXPECT_GT(size, other * 4);
}

TEST_P(RoundTripTest, NumpyReadsWhatWeWrite) {
  if (!python_has_numpy()) GTEST_SKIP() << "/usr/bin/python3 with numpy is not available";
  const bool compress = GetParam();
  TempDir dir;
  const std::string path = dir.file("for_numpy.npz");
  sample_npz().save(path, compress);
  const std::string code =
      "import math, zipfile, numpy as np\n"
      "p = '" +
      path +
      "'\n"
      "with zipfile.ZipFile(p) as z:\n"
      "    assert z.testzip() is None\n"
      "    methods = {i.compress_type for i in z.infolist()}\n"
      "    assert methods == {" +
      (compress ? "zipfile.ZIP_DEFLATED" : "zipfile.ZIP_STORED") +
      "}, methods\n"
      "d = np.load(p)\n"
      "assert d['f32'].dtype == np.float32 and d['f32'].shape == (2, 3)\n"
      "assert d['f32'].tolist() == [[0.5, -1.25, 3.0], [np.float32(1e-30), -0.0, 65504.0]]\n"
      "assert d['f64'].dtype == np.float64 and d['f64'].shape == (2, 1, 2)\n"
      "assert d['f64'][0, 0, 0] == math.pi and d['f64'][1, 0, 0] == 1e300\n"
      "assert d['i32'].dtype == np.int32 and d['i32'].tolist() == [-2**31, 0, 42]\n"
      "assert d['i64'].dtype == np.int64 and d['i64'].tolist() == [2**63 - 1, -5]\n"
      "assert d['u8'].dtype == np.uint8 and d['u8'].shape == (3, 1) and d['u8'].ravel().tolist() "
      "== [0, 255, 7]\n"
      "assert d['flags'].dtype == np.bool_ and d['flags'].tolist() == [[True, False], [False, "
      "True]]\n"
      "assert d['scalar'].shape == () and float(d['scalar']) == math.pi\n"
      "assert d['empty'].shape == (0, 55, 3) and d['empty'].dtype == np.float32\n"
      "assert d['name'].shape == () and str(d['name']) == 'neutral \\u2014 "
      "\\u00dcn\\u00efc\\u00f6d\\u00e9 \\U0001F389'\n"
      "assert d['joints'].tolist() == ['pelvis', '', '\\u5de6\\u624b']\n"
      "assert d['raw_int16'].dtype == np.int16 and d['raw_int16'].tolist() == [-255, -1]\n"
      "assert d['raw_uint64'].dtype == np.uint64 and d['raw_uint64'].tolist() == [2**64 - 255, "
      "2**64 - 1]\n"
      "assert (d['ramp'].ravel() == np.arange(30000) % 100).all()\n"
      "assert sorted(d.files) == sorted(['f32', 'f64', 'i32', 'i64', 'u8', 'flags', 'scalar', "
      "'empty',\n"
      "    'name', 'joints', 'raw_int8', 'raw_int16', 'raw_uint16', 'raw_uint32', 'raw_uint64', "
      "'ramp'])\n";
  EXPECT_TRUE(run_python(dir, code)) << "numpy could not read " << path;
}

INSTANTIATE_TEST_SUITE_P(CompressModes, RoundTripTest, ::testing::Bool(),
                         [](const auto& info) { return info.param ? "Deflated" : "Stored"; });

TEST(NpzTest, EmptyArchiveRoundTripsAndNumpyReadsIt) {
  TempDir dir;
  const std::string path = dir.file("empty.npz");
  Npz().save(path);
  EXPECT_TRUE(Npz::load(path).keys().empty());
  if (python_has_numpy()) {
    EXPECT_TRUE(
        run_python(dir, "import numpy as np\nassert np.load('" + path + "').files == []\n"));
  }
}

// ---- bad input ----------------------------------------------------------------------------------

struct BadCase {
  const char* file;
  const char* key;  // "" when the error is about the whole archive
  const char* message;
};

class BadInputTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInputTest, ThrowsIoErrorNamingFileAndKey) {
  const BadCase& c = GetParam();
  const std::string path = fixture(c.file);
  const std::string key = *c.key ? std::string("key '") + c.key + "'" : "";
  const std::string msg = io_error([&] { Npz::load(path); });
  EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;  // starts with the path
  EXPECT_NE(msg.find(key), std::string::npos) << msg;
  EXPECT_NE(msg.find(c.message), std::string::npos) << msg;

  const std::vector<uint8_t> bytes = read_bytes(path);
  const std::string mem =
      io_error([&] { Npz::load_from_memory(bytes.data(), bytes.size(), "m.npz"); });
  EXPECT_EQ(mem.rfind("m.npz: ", 0), 0u) << mem;
  EXPECT_NE(mem.find(key), std::string::npos) << mem;
  EXPECT_NE(mem.find(c.message), std::string::npos) << mem;
}

INSTANTIATE_TEST_SUITE_P(
    Fixtures, BadInputTest,
    ::testing::Values(
        BadCase{"truncated.npz", "weights",
                "key 'weights': truncated data (expected 2304 bytes, got 17)"},
        BadCase{"pickled.npz", "objects", "pickled data is refused"},
        BadCase{"bigendian.npz", "weights", "big-endian data ('>f4') is not supported"},
        BadCase{"corrupt_deflate.npz", "weights", "corrupt member data"},
        BadCase{"bad_crc.npz", "weights", "CRC"},
        BadCase{"huge_shape.npz", "weights",
                "truncated data (expected 8000000000000 bytes, got 8)"},
        BadCase{"overflow_shape.npz", "weights", "is too large"},
        BadCase{"lying_size.npz", "weights", "corrupt archive"},
        BadCase{"bad_header.npz", "weights", "missing 'shape'"},
        BadCase{"not_npy_member.npz", "weights", "not an npy array"},
        BadCase{"duplicate_key.npz", "weights", "duplicate key"},
        BadCase{"bzip2.npz", "weights", "unsupported compression method"},
        BadCase{"float16.npz", "weights", "unsupported dtype '<f2'"},
        BadCase{"structured.npz", "weights", "structured dtypes are not supported"},
        BadCase{"trailing.npz", "weights", "trailing data (expected 12 bytes, got 16)"},
        BadCase{"truncated_archive.npz", "", "not an npz (zip) archive"},
        BadCase{"not_a_zip.npz", "", "not an npz (zip) archive"},
        BadCase{"f32_2x3.npy", "", "is an .npy array, not an .npz archive"}),
    [](const auto& info) {
      std::string n = info.param.file;
      for (char& ch : n) {
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      }
      return n;
    });

TEST(NpzTest, UnopenableFiles) {
  TempDir dir;
  const std::string missing = dir.file("missing.npz");
  EXPECT_EQ(io_error([&] { Npz::load(missing); }),
            missing + ": cannot open (No such file or directory)");
  EXPECT_EQ(io_error([&] { Npz::load(dir.path()); }),
            dir.path() + ": is a directory, not an npz archive");
  const std::string empty = dir.file("empty.npz");
  write_bytes(empty, {});
  EXPECT_EQ(io_error([&] { Npz::load(empty); }), empty + ": empty file, not an npz archive");
  EXPECT_EQ(io_error([&] { Npz::load_from_memory(nullptr, 0, "e.npz"); }),
            "e.npz: empty file, not an npz archive");
}

TEST(NpzTest, MissingKeyAndWrongShapeMessages) {
  const std::string path = fixture("dtypes_stored.npz");
  const Npz npz = Npz::load(path);
  EXPECT_FALSE(npz.has("weights"));
  EXPECT_TRUE(npz.has("f4"));
  EXPECT_EQ(io_error([&] { npz.at("weights"); }), path + ": missing key 'weights'");
  EXPECT_EQ(io_error([&] { npz.floats("weights", {-1}, "(V)"); }),
            path + ": missing key 'weights'");
  EXPECT_EQ(io_error([&] {
              npz.floats("f4", {-1, 55}, "(V,55)");
            }),
            path + ": key 'f4': expected (V,55), got (3,4) float32");
  EXPECT_EQ(io_error([&] {
              npz.doubles("f8", {2, 3}, "(F,3)");
            }),
            path + ": key 'f8': expected (F,3), got (2,3,4) float64");
  std::vector<int64_t> actual;
  EXPECT_EQ(io_error([&] {
              npz.ints("names", {2, 3}, "(2,3)", &actual);
            }),
            path + ": key 'names': expected (2,3) numeric, got (2,3) unicode");
  EXPECT_EQ(actual, (std::vector<int64_t>{2, 3}));
  EXPECT_EQ(io_error([&] { npz.string("f4"); }),
            path + ": key 'f4': expected a string, got (3,4) float32");
  EXPECT_EQ(io_error([&] { npz.string("names"); }),
            path + ": key 'names': expected a string, got (2,3) unicode");
  EXPECT_EQ(io_error([&] { npz.scalar("f4"); }),
            path + ": key 'f4': expected a scalar, got (3,4) float32");
  EXPECT_EQ(io_error([&] { npz.scalar("text"); }),
            path + ": key 'text': expected a scalar, got () unicode");
  // -1 matches any size, and any numeric dtype converts.
  EXPECT_EQ(npz.floats("f4", {-1, -1}, "(N,M)").size(), 12u);
  EXPECT_EQ(npz.ints("f4", {3, 4}, "(3,4)")[11], 4);  // 11 * 0.5 - 1 = 4.5, truncated
  EXPECT_EQ(npz.doubles("u1", {4}, "(4)"), (std::vector<double>{0, 1, 128, 255}));
}

TEST(NpyTest, MalformedHeadersAreRejected) {
  const std::string tail = ", 'fortran_order': False, 'shape': (2,), }\n";
  const struct {
    std::string header;
    std::string message;
  } cases[] = {
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (2), }", "'shape' is not a tuple"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (-2,), }", "non-negative"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (2.5,), }", "expected ',' or ')'"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (2,), 'x': 1}", "unexpected key 'x'"},
      {"{'descr': '<f4', 'descr': '<f4', 'fortran_order': False, 'shape': (2,)}",
       "duplicate key 'descr'"},
      {"{'descr': '<f4', 'fortran_order': 0, 'shape': (2,), }",
       "'fortran_order' is not True or False"},
      {"{'descr': '<f4', 'shape': (2,), }", "missing 'fortran_order'"},
      {"{'fortran_order': False, 'shape': (2,), }", "missing 'descr'"},
      {"__import__('os').system('echo pwned')", "unexpected character '_'"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (2,)", "unterminated dictionary"},
      {"{'descr': '<f4, 'fortran_order': False}", "expected ',' or '}'"},
      {"{'descr' '<f4'}", "expected ':'"},
      {"{'descr': os.system}", "unexpected name 'os'"},
      {"['descr']", "not a dictionary"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (2,), } trailing", "unexpected text"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': "
       "((((((((((((((((((((1,),),),),),),),),),),),),),),),),),),),), }",
       "nested too deeply"},
      {"{'descr': '<f4', 'fortran_order': False, 'shape': (99999999999999999999,), }",
       "number too large"},
      {"{'descr': '|O'" + tail, "pickled data is refused"},
      {"{'descr': '<O8'" + tail, "pickled data is refused"},
      {"{'descr': '>U3'" + tail, "big-endian data ('>U3')"},
      {"{'descr': '>i8'" + tail, "big-endian data ('>i8')"},
      {"{'descr': '<c8'" + tail, "unsupported dtype '<c8'"},
      {"{'descr': '<M8[ns]'" + tail, "unsupported dtype '<M8[ns]'"},
      {"{'descr': '|S4'" + tail, "unsupported dtype '|S4'"},
      {"{'descr': ''" + tail, "empty descr"},
      {"{'descr': [('x', '<f4')]" + tail, "structured dtypes"},
  };
  for (const auto& c : cases) {
    const std::string msg = npy_error(npy_with_header(c.header, std::vector<uint8_t>(8, 0)));
    EXPECT_EQ(msg.rfind("x.npy: key 'k': ", 0), 0u) << msg;
    EXPECT_NE(msg.find(c.message), std::string::npos) << c.header << " -> " << msg;
  }
  std::string rank65 = "{'descr': '<f4', 'fortran_order': False, 'shape': (";
  for (int i = 0; i < 65; ++i) rank65 += "1,";
  EXPECT_NE(npy_error(npy_with_header(rank65 + "), }", {0, 0, 0, 0})).find("rank 65"),
            std::string::npos);

  // Prefix problems.
  EXPECT_NE(npy_error({'P', 'K', 3, 4}).find("bad magic"), std::string::npos);
  EXPECT_NE(npy_error({0x93, 'N', 'U', 'M', 'P', 'Y', 1}).find("truncated npy header"),
            std::string::npos);
  std::vector<uint8_t> v4 = npy_with_header("{}", {}, 1);
  v4[6] = 4;
  EXPECT_NE(npy_error(v4).find("unsupported npy format version 4.0"), std::string::npos);
  std::vector<uint8_t> long_len = npy_with_header("{'descr': '<f4'}");
  long_len[8] = 0xff;
  EXPECT_NE(npy_error(long_len).find("truncated npy header (expected 255 bytes"),
            std::string::npos);
  std::vector<uint8_t> huge = npy_with_header("{}", {}, 2);
  huge[11] = 0x7f;
  EXPECT_NE(npy_error(huge).find("npy header too large"), std::string::npos);
}

TEST(NpyTest, ByteOrderFreeAndOddButValidHeaders) {
  // '>u1' has no byte order to speak of; bools other than 0/1 are normalised.
  const std::vector<uint8_t> one =
      npy_with_header("{'descr': '>u1', 'fortran_order': False, 'shape': (2,)}", {7, 9});
  EXPECT_EQ(parse_npy(one.data(), one.size(), "x").to_vector<int>(), (std::vector<int>{7, 9}));
  const std::vector<uint8_t> b =
      npy_with_header("{\"descr\": \"|b1\", \"fortran_order\": True, \"shape\": (3,)}", {0, 2, 1});
  EXPECT_EQ(parse_npy(b.data(), b.size(), "x").bytes, (std::vector<uint8_t>{0, 1, 1}));
  const std::vector<uint8_t> q =
      npy_with_header("{'descr': '?', 'fortran_order': False, 'shape': ()}", {1});
  EXPECT_EQ(parse_npy(q.data(), q.size(), "x").dtype, DType::kBool);
  // Zero-size arrays with absurd other dimensions are fine and allocate nothing.
  const std::vector<uint8_t> z = npy_with_header(
      "{'descr': '<f8', 'fortran_order': True, 'shape': (0, 9223372036854775807, 2)}");
  EXPECT_EQ(parse_npy(z.data(), z.size(), "x").numel(), 0);
  // A 2-D Fortran unicode array in a v3 (UTF-8) header.
  std::vector<uint8_t> data;
  for (uint32_t cp : {0x61u, 0u, 0x62u, 0x63u, 0x1F600u, 0u, 0xe9u, 0u}) {
    for (int k = 0; k < 4; ++k) data.push_back(static_cast<uint8_t>(cp >> (8 * k)));
  }
  const std::vector<uint8_t> f =
      npy_with_header("{'descr': '<U2', 'fortran_order': True, 'shape': (2, 2), }", data, 3);
  EXPECT_EQ(parse_npy(f.data(), f.size(), "x").strings,
            (std::vector<std::string>{"a", "😀", "bc", "é"}));
}

// Found by npz_fuzz: a zero after dimensions whose product overflows made numel() overflow.
TEST(NpyTest, ZeroSizeArrayWithHugeLeadingDimensionsRoundTrips) {
  const std::vector<uint8_t> buf = npy_with_header(
      "{'descr': '<i4', 'fortran_order': False, 'shape': (2064006640064047008, 6, 0, 16), }");
  const NpyArray a = parse_npy(buf.data(), buf.size(), "x");
  EXPECT_EQ(a.numel(), 0);
  const std::vector<uint8_t> again = serialize_npy(a);
  const NpyArray b = parse_npy(again.data(), again.size(), "x");
  EXPECT_EQ(b.shape, a.shape);
  EXPECT_EQ(b.numel(), 0);
  NpyArray too_big;
  too_big.shape = {1ll << 40, 1ll << 40};
  EXPECT_THROW(too_big.numel(), std::overflow_error);
}

TEST(NpyTest, InvalidUnicodeIsRejected) {
  for (uint32_t cp : {0x110000u, 0xd800u, 0xffffffffu}) {
    std::vector<uint8_t> data(4);
    for (int k = 0; k < 4; ++k) data[k] = static_cast<uint8_t>(cp >> (8 * k));
    const std::string msg = npy_error(
        npy_with_header("{'descr': '<U1', 'fortran_order': False, 'shape': (1,), }", data));
    EXPECT_NE(msg.find("x.npy: key 'k': invalid unicode code point"), std::string::npos) << msg;
  }
}

// ---- writing: validation and atomicity ----------------------------------------------------------

TEST(NpzSaveTest, InconsistentArraysAreRefusedNamingTheKey) {
  TempDir dir;
  const std::string path = dir.file("bad.npz");
  Npz npz;
  NpyArray short_bytes;
  short_bytes.dtype = DType::kFloat32;
  short_bytes.shape = {4};
  short_bytes.bytes.resize(12);
  npz.set("weights", short_bytes);
  EXPECT_NE(
      io_error([&] { npz.save(path); }).find(path + ": key 'weights': (4,) float32 holds 12 bytes"),
      std::string::npos);
  Npz bad_utf8;
  bad_utf8.set("name", NpyArray::from_string("\xff\xfe"));
  EXPECT_NE(io_error([&] {
              bad_utf8.save(path);
            }).find(path + ": key 'name': element 0 is not valid UTF-8"),
            std::string::npos);
  Npz negative;
  NpyArray neg;
  neg.shape = {-1};
  negative.set("weights", neg);
  EXPECT_NE(io_error([&] { negative.save(path); }).find("negative dimension"), std::string::npos);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(NpzSaveTest, SaveIntoMissingDirectoryLeavesNothing) {
  TempDir dir;
  const std::string path = dir.file("no/such/dir/out.npz");
  const std::string msg = io_error([&] { sample_npz().save(path); });
  EXPECT_EQ(msg.rfind(path + ": cannot create temporary file", 0), 0u) << msg;
  EXPECT_TRUE(dir.entries().empty());
}

TEST(NpzSaveTest, FailedSaveKeepsTheOldFile) {
  TempDir dir;
  const std::string path = dir.file("body.npz");
  sample_npz().save(path);
  const std::vector<uint8_t> before = read_bytes(path);

  Npz broken = sample_npz();
  NpyArray bad;
  bad.dtype = DType::kFloat64;
  bad.shape = {3};
  broken.set("zzz_last", bad);  // fails after every other member has been serialised
  EXPECT_NE(io_error([&] { broken.save(path); }).find("key 'zzz_last'"), std::string::npos);
  EXPECT_EQ(read_bytes(path), before);
  EXPECT_EQ(dir.entries(), (std::set<std::string>{"body.npz"}));
  EXPECT_EQ(Npz::load(path).keys(), sample_npz().keys());
}

TEST(NpzSaveTest, FailedRenameRemovesTheTemporaryFile) {
  TempDir dir;
  // A non-empty directory where the file should go: the archive is written, rename() fails.
  const std::string path = dir.file("target.npz");
  fs::create_directory(path);
  write_bytes(path + "/keep", {1, 2, 3});
  const std::string msg = io_error([&] { sample_npz().save(path); });
  EXPECT_EQ(msg.rfind(path + ": cannot replace file", 0), 0u) << msg;
  EXPECT_EQ(dir.entries(), (std::set<std::string>{"target.npz"}));
  EXPECT_EQ(read_bytes(path + "/keep"), (std::vector<uint8_t>{1, 2, 3}));
}

TEST(NpzSaveTest, ReplacingAFileKeepsItsPermissions) {
  TempDir dir;
  const std::string path = dir.file("perm.npz");
  sample_npz().save(path);
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  sample_npz().save(path, false);
  struct stat st;
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
}

// ---- small pieces -------------------------------------------------------------------------------

TEST(NpyArrayTest, DescribeNamesAndBuilders) {
  NpyArray a;
  a.dtype = DType::kFloat64;
  a.shape = {120, 52, 3};
  EXPECT_EQ(a.describe(), "(120,52,3) float64");
  EXPECT_EQ(a.numel(), 120 * 52 * 3);
  a.shape = {};
  EXPECT_EQ(a.describe(), "() float64");
  EXPECT_EQ(a.numel(), 1);
  a.shape = {7};
  EXPECT_EQ(a.describe(), "(7,) float64");
  EXPECT_EQ(dtype_name(DType::kUInt16), "uint16");
  EXPECT_EQ(dtype_name(DType::kUnicode), "unicode");
  EXPECT_EQ(dtype_size(DType::kBool), 1);
  EXPECT_EQ(dtype_size(DType::kInt16), 2);
  EXPECT_EQ(dtype_size(DType::kFloat32), 4);
  EXPECT_EQ(dtype_size(DType::kUInt64), 8);
  EXPECT_EQ(dtype_size(DType::kUnicode), 0);

  EXPECT_THROW(NpyArray::from_strings({2}, {"one"}), std::invalid_argument);
  EXPECT_THROW(NpyArray::from_float32({-1}, nullptr), std::invalid_argument);
  EXPECT_THROW(NpyArray::from_string("x").to_vector<float>(), std::logic_error);
  const NpyArray s = NpyArray::from_string("x");
  EXPECT_TRUE(s.shape.empty());
  EXPECT_EQ(s.strings, (std::vector<std::string>{"x"}));

  // Float to integer conversion saturates instead of being undefined.
  const std::vector<double> odd = {std::nan(""), 1e300, -1e300, -3.9};
  const std::vector<int32_t> ints = NpyArray::from_float64({4}, odd.data()).to_vector<int32_t>();
  EXPECT_EQ(ints, (std::vector<int32_t>{0, std::numeric_limits<int32_t>::max(),
                                        std::numeric_limits<int32_t>::min(), -3}));
}

TEST(NpzTest, UnsavedNpzNamesItselfInMessages) {
  Npz npz;
  EXPECT_EQ(io_error([&] { npz.at("x"); }), "<unsaved npz>: missing key 'x'");
  EXPECT_EQ(npz.path(), "");
}

}  // namespace
}  // namespace imos::io
