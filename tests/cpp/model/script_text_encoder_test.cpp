// Tests for model/script_text_encoder.h with tiny TorchScript modules built here in C++
// (torch::jit::Module::define), saved to a temporary directory and loaded back.
#include "model/script_text_encoder.h"

#include <gtest/gtest.h>
#include <torch/script.h>
#include <torch/torch.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/io_error.h"
#include "support/error_of.h"

namespace imos::model {
namespace {

namespace fs = std::filesystem;

constexpr int64_t kVocab = 12;  // rows of the embedding
constexpr int64_t kDim = 8;

// Embedding rows sin(0.37 * (i*D + k)): fixed numbers, no RNG.
torch::Tensor tiny_embedding() {
  return torch::sin(torch::arange(kVocab * kDim, torch::kFloat32).reshape({kVocab, kDim}) * 0.37);
}

// forward(ids (1,L)) -> (1,D): mean of the embedding rows of the non-pad (id != 0) tokens.
const char* kForward = R"(
def forward(self, ids: Tensor) -> Tensor:
    e = torch.embedding(self.emb, ids)
    mask = (ids != 0).float().unsqueeze(-1)
    return (e * mask).sum(1) / mask.sum(1).clamp(min=1.0)
)";

// tokenize(text) -> (L,) ids from the characters: 1 + ord(c) % (V-1).
const char* kTokenize = R"(
def tokenize(self, text: str) -> Tensor:
    ids: List[int] = []
    for c in text.lower():
        ids.append(1 + ord(c) % 11)
    return torch.tensor(ids)
)";

// vocab.txt: line i is token i. 0 pad, 1 bos, 2 eos, 3 unk, then words and punctuation.
const std::vector<std::string> kVocabLines = {"<pad>", "<bos>", "<eos>", "<unk>", "drink", "the",
                                              "cup", "pass", "call", "phone", ",", "!"};

class ScriptTextEncoderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("imos_script_text_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    std::ofstream v(dir_ / "vocab.txt");
    for (const std::string& t : kVocabLines) v << t << "\n";
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string save_module(const std::string& name, bool with_tokenize, const char* forward = kForward) {
    torch::jit::Module m("TinyText");
    m.register_parameter("emb", tiny_embedding(), /*requires_grad=*/false);
    m.define(forward);
    if (with_tokenize) m.define(kTokenize);
    const std::string p = (dir_ / name).string();
    m.save(p);
    return p;
  }
  void write(const std::string& name, const std::string& text) { std::ofstream(dir_ / name) << text; }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

using testing_support::error_of;

// Expected output: normalise(mean of the embedding rows `ids` that are not pad).
Eigen::VectorXf expected(const std::vector<int64_t>& ids) {
  const torch::Tensor e = tiny_embedding();
  Eigen::VectorXf s = Eigen::VectorXf::Zero(kDim);
  int n = 0;
  for (int64_t id : ids) {
    if (id == 0) continue;
    for (int k = 0; k < kDim; ++k) s[k] += e[id][k].item<float>();
    ++n;
  }
  s /= static_cast<float>(n);
  return s.normalized();
}

TEST_F(ScriptTextEncoderTest, VocabularyTokenizerAndProbe) {
  const std::string model = save_module("tiny.pt", false);
  write("tiny.json", R"({"vocab": "vocab.txt", "bos_id": 1, "eos_id": 2, "pad_id": 0, "max_length": 6})");
  const ScriptTextEncoder enc(model);  // config found next to the model
  EXPECT_EQ(enc.dim(), kDim);          // from the probe forward
  EXPECT_EQ(enc.name(), "script");
  EXPECT_FALSE(enc.uses_module_tokenizer());
  EXPECT_EQ(enc.tokenize("Drink the CUP!"), (std::vector<int64_t>{1, 4, 5, 6, 11, 2}));
  EXPECT_EQ(enc.tokenize("drink"), (std::vector<int64_t>{1, 4, 2, 0, 0, 0}));
  // Too long: truncated, EOS kept.
  EXPECT_EQ(enc.tokenize("drink the cup , pass call"), (std::vector<int64_t>{1, 4, 5, 6, 10, 2}));

  const Eigen::VectorXf a = enc.encode("drink");
  ASSERT_EQ(a.size(), kDim);
  EXPECT_NEAR(a.norm(), 1.0f, 1e-5f);
  EXPECT_EQ(a, enc.encode("drink"));                         // deterministic
  EXPECT_TRUE(a.isApprox(expected({1, 4, 2}), 1e-5f));       // = the module's maths
  EXPECT_FALSE(a.isApprox(enc.encode("pass"), 1e-3f));
  // Through the generic interface, as the trainer would use it.
  const text::IntentEncoder& generic = enc;
  const text::EmbeddingMatrix m = text::encode_intents(generic, {"drink", "call"});
  EXPECT_EQ(m.rows(), 2);
  EXPECT_EQ(m.cols(), kDim);
  EXPECT_EQ(Eigen::VectorXf(m.row(0).transpose()), a);
}

TEST_F(ScriptTextEncoderTest, UnknownTokens) {
  const std::string model = save_module("tiny.pt", false);
  write("no_unk.json", R"({"vocab": "vocab.txt", "bos_id": 1, "eos_id": 2})");
  const ScriptTextEncoder skip(model, path("no_unk.json"));
  std::vector<std::string> warnings;
  const text::WarningHandler previous =
      text::set_warning_handler([&](const std::string& m) { warnings.push_back(m); });
  EXPECT_EQ(skip.encode("drink zebra"), skip.encode("drink"));  // left out, with a warning
  text::set_warning_handler(previous);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("zebra"), std::string::npos) << warnings[0];
  const std::string msg = error_of<std::invalid_argument>([&] { skip.encode("zebra okapi"); });
  EXPECT_NE(msg.find("no token of it is in the vocabulary"), std::string::npos) << msg;
  EXPECT_THROW(skip.encode("   "), std::invalid_argument);

  write("unk.json", R"({"vocab": "vocab.txt", "unk_id": 3, "lowercase": false, "normalize": false})");
  const ScriptTextEncoder with_unk(model, path("unk.json"));
  EXPECT_EQ(with_unk.tokenize("drink Drink zebra"), (std::vector<int64_t>{4, 3, 3}));
  const torch::Tensor row = tiny_embedding()[4].contiguous();
  const Eigen::VectorXf raw = Eigen::Map<const Eigen::VectorXf>(row.data_ptr<float>(), kDim);
  EXPECT_TRUE(with_unk.encode("drink").isApprox(raw, 1e-5f));  // "normalize": false
}

TEST_F(ScriptTextEncoderTest, ModuleOwnTokenizer) {
  const std::string model = save_module("tok.pt", true);  // no config file at all
  const ScriptTextEncoder enc(model);
  EXPECT_TRUE(enc.uses_module_tokenizer());
  EXPECT_EQ(enc.dim(), kDim);
  const std::vector<int64_t> ids = enc.tokenize("Ab");
  EXPECT_EQ(ids, (std::vector<int64_t>{1 + 'a' % 11, 1 + 'b' % 11}));
  EXPECT_TRUE(enc.encode("Ab").isApprox(expected(ids), 1e-5f));
}

TEST_F(ScriptTextEncoderTest, ClearErrors) {
  std::string msg = error_of<IoError>([&] { ScriptTextEncoder{path("missing.pt")}; });
  EXPECT_NE(msg.find("missing.pt"), std::string::npos) << msg;

  write("garbage.pt", "not a zip");
  msg = error_of<IoError>([&] { ScriptTextEncoder{path("garbage.pt")}; });
  EXPECT_NE(msg.find("not a loadable TorchScript module"), std::string::npos) << msg;

  const std::string model = save_module("tiny.pt", false);
  msg = error_of<IoError>([&] { ScriptTextEncoder{model}; });  // no tokenize(), no tiny.json
  EXPECT_NE(msg.find("no tokenize() method"), std::string::npos) << msg;
  EXPECT_NE(msg.find("tiny.json"), std::string::npos) << msg;

  write("tiny.json", R"({"vocab": "vocab.txt", "bos_id": "one"})");
  msg = error_of<IoError>([&] { ScriptTextEncoder{model}; });
  EXPECT_NE(msg.find("key 'bos_id'"), std::string::npos) << msg;

  write("tiny.json", R"({"bos_id": 1})");
  msg = error_of<IoError>([&] { ScriptTextEncoder{model}; });
  EXPECT_NE(msg.find("missing key 'vocab'"), std::string::npos) << msg;

  write("tiny.json", R"({"vocab": "nowhere.txt"})");
  msg = error_of<IoError>([&] { ScriptTextEncoder{model}; });
  EXPECT_NE(msg.find("nowhere.txt"), std::string::npos) << msg;

  write("tiny.json", "{ not json");
  msg = error_of<IoError>([&] { ScriptTextEncoder{model}; });
  EXPECT_NE(msg.find("not valid JSON"), std::string::npos) << msg;

  // A forward that breaks the contract (integer output) is caught by the probe.
  const std::string bad = save_module("bad.pt", false, R"(
def forward(self, ids: Tensor) -> Tensor:
    return ids
)");
  write("bad.json", R"({"vocab": "vocab.txt"})");
  msg = error_of<IoError>([&] { ScriptTextEncoder{bad}; });
  EXPECT_NE(msg.find("probe forward failed"), std::string::npos) << msg;
  EXPECT_NE(msg.find("floating-point"), std::string::npos) << msg;
}

}  // namespace
}  // namespace imos::model
