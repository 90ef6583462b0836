// Tests of io/gltf_export.h: the written .glb is read back with tinygltf and checked for its
// structure (nodes, skin, animation, key times), and a small CPU evaluation of the glTF data
// (node TRS chain x inverse bind matrices x weights, at the animation's keys) must reproduce
// body::forward's joints and vertices. Bad input throws IoError naming the field or path and
// leaves no file behind.
#include <gtest/gtest.h>
#include <tiny_gltf.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include "body/body_model.h"
#include "body/forward.h"
#include "io/gltf_export.h"
#include "io/npz.h"
#include "math/rotation.h"
#include "support/random_body.h"

namespace imos::io {
namespace {

namespace fs = std::filesystem;
using body::BodyModel;
using testing_support::random_model_npz;

class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("imos_gltf_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(path_)) out.push_back(e.path().filename().string());
    return out;
  }

 private:
  fs::path path_;
};

BodyModel random_body(const TempDir& dir, int V, bool posedirs, unsigned seed) {
  const std::string p = dir.file("body" + std::to_string(seed) + ".npz");
  random_model_npz(V, 10, posedirs, seed).save(p);
  return body::load_body_model(p);
}

// Gives every vertex `k` influences with random positive weights summing to 1 (the random body
// has 2; SMPL-X has up to 8 or so), so that the exporter needs JOINTS_1 / WEIGHTS_1.
void densify_weights(BodyModel& b, int k, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.05f, 1.0f);
  std::vector<Eigen::Triplet<float>> t;
  for (int v = 0; v < b.num_vertices(); ++v) {
    std::vector<float> w(k);
    float sum = 0;
    for (auto& x : w) sum += (x = u(rng));
    for (int i = 0; i < k; ++i) t.emplace_back(v, (v * 13 + i * 7) % kNumJoints, w[i] / sum);
  }
  b.weights = body::SparseRowMatrixf(b.num_vertices(), kNumJoints);
  b.weights.setFromTriplets(t.begin(), t.end());
}

Motion random_motion(int F, unsigned seed, float fps = 30.0f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Motion m = Motion::zeros(F);
  m.fps = fps;
  m.intent = "drink";
  m.object_name = "cup";
  m.seed = seed;
  for (int i = 0; i < m.poses.size(); ++i) m.poses.data()[i] = 0.6f * u(rng);
  Eigen::Vector3f walk(0.3f, 0.9f, -0.2f);
  for (int f = 0; f < F; ++f) {
    walk += 0.05f * Eigen::Vector3f(u(rng), u(rng), u(rng));
    m.transl.row(f) = walk.transpose();
    const Eigen::Vector3d r(2 * u(rng), 2 * u(rng), 2 * u(rng));
    const Eigen::Matrix3d R = math::matrix_from_axis_angle<double>(r);
    for (int k = 0; k < 9; ++k) m.object_rotation(f, k) = static_cast<float>(R(k / 3, k % 3));
    m.object_translation.row(f) = Eigen::Vector3f(u(rng), 1.0f + u(rng), u(rng)).transpose() * 0.5f;
  }
  for (int b = 0; b < kNumBetas; ++b) m.betas(b) = 2 * u(rng);
  return m;
}

TriMesh tetrahedron() {
  TriMesh t;
  t.V.resize(4, 3);
  t.V << 0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0, 0, 0, 0.1f;
  t.F.resize(4, 3);
  t.F << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return t;
}

tinygltf::Model load_glb(const std::string& path) {
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  const bool ok = loader.LoadBinaryFromFile(&model, &err, &warn, path);
  EXPECT_TRUE(ok) << err;
  EXPECT_TRUE(err.empty()) << err;
  EXPECT_TRUE(warn.empty()) << warn;
  return model;
}

// Every component of accessor `index` as double (float, or unsigned byte/short/int).
std::vector<double> read_accessor(const tinygltf::Model& m, int index) {
  const tinygltf::Accessor& a = m.accessors.at(index);
  const tinygltf::BufferView& bv = m.bufferViews.at(a.bufferView);
  const unsigned char* p = m.buffers.at(bv.buffer).data.data() + bv.byteOffset + a.byteOffset;
  const int n = tinygltf::GetNumComponentsInType(a.type);
  const int size = tinygltf::GetComponentSizeInBytes(a.componentType);
  const int stride = a.ByteStride(bv);
  std::vector<double> out;
  out.reserve(a.count * n);
  for (size_t i = 0; i < a.count; ++i)
    for (int c = 0; c < n; ++c) {
      const unsigned char* q = p + i * stride + c * size;
      switch (a.componentType) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: { float x; std::memcpy(&x, q, 4); out.push_back(x); break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out.push_back(*q); break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t x; std::memcpy(&x, q, 2); out.push_back(x); break; }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t x; std::memcpy(&x, q, 4); out.push_back(x); break; }
        default: ADD_FAILURE() << "unexpected component type " << a.componentType;
      }
    }
  return out;
}

int node_named(const tinygltf::Model& m, const std::string& name) {
  for (size_t i = 0; i < m.nodes.size(); ++i)
    if (m.nodes[i].name == name) return static_cast<int>(i);
  return -1;
}

// The glTF data evaluated at animation key `k`: global node matrices and skinned vertices, in
// double, following the specification (local = T R S, global = parent global x local,
// skinned vertex = sum over sets and slots of w (global(joint) x IBM) [p; 1]).
struct Evaluated {
  std::vector<Eigen::Matrix4d> global;
  Eigen::MatrixXd vertices;  // (V,3) of the skinned mesh
};

Evaluated evaluate(const tinygltf::Model& m, size_t k) {
  const size_t N = m.nodes.size();
  std::vector<Eigen::Vector3d> T(N, Eigen::Vector3d::Zero()), S(N, Eigen::Vector3d::Ones());
  std::vector<Eigen::Quaterniond> R(N, Eigen::Quaterniond::Identity());
  for (size_t i = 0; i < N; ++i) {
    const auto& n = m.nodes[i];
    EXPECT_TRUE(n.matrix.empty());
    if (!n.translation.empty()) T[i] = Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]);
    if (!n.rotation.empty()) R[i] = Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]);
    if (!n.scale.empty()) S[i] = Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]);
  }
  const auto& anim = m.animations.at(0);
  for (const auto& ch : anim.channels) {
    const auto& s = anim.samplers.at(ch.sampler);
    const std::vector<double> out = read_accessor(m, s.output);
    if (ch.target_path == "translation")
      T[ch.target_node] = Eigen::Vector3d(out[3 * k], out[3 * k + 1], out[3 * k + 2]);
    else if (ch.target_path == "rotation")
      R[ch.target_node] = Eigen::Quaterniond(out[4 * k + 3], out[4 * k], out[4 * k + 1], out[4 * k + 2]);
    else
      ADD_FAILURE() << "unexpected channel path " << ch.target_path;
  }
  Evaluated e;
  e.global.assign(N, Eigen::Matrix4d::Identity());
  std::function<void(int, const Eigen::Matrix4d&)> visit = [&](int i, const Eigen::Matrix4d& parent) {
    Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
    local.topLeftCorner<3, 3>() = R[i].normalized().toRotationMatrix() * S[i].asDiagonal();
    local.topRightCorner<3, 1>() = T[i];
    e.global[i] = parent * local;
    for (int c : m.nodes[i].children) visit(c, e.global[i]);
  };
  for (int root : m.scenes.at(0).nodes) visit(root, Eigen::Matrix4d::Identity());

  // The skinned mesh node.
  int mesh_node = -1;
  for (size_t i = 0; i < N; ++i)
    if (m.nodes[i].skin >= 0) mesh_node = static_cast<int>(i);
  EXPECT_GE(mesh_node, 0);
  const auto& skin = m.skins.at(m.nodes[mesh_node].skin);
  const std::vector<double> ibm = read_accessor(m, skin.inverseBindMatrices);
  std::vector<Eigen::Matrix4d> joint_matrix(skin.joints.size());
  for (size_t j = 0; j < skin.joints.size(); ++j)
    joint_matrix[j] = e.global[skin.joints[j]] * Eigen::Map<const Eigen::Matrix4d>(ibm.data() + 16 * j);  // column-major
  const auto& prim = m.meshes.at(m.nodes[mesh_node].mesh).primitives.at(0);
  const std::vector<double> pos = read_accessor(m, prim.attributes.at("POSITION"));
  const size_t V = pos.size() / 3;
  std::vector<std::vector<double>> J, W;
  for (int s = 0; prim.attributes.count("JOINTS_" + std::to_string(s)); ++s) {
    J.push_back(read_accessor(m, prim.attributes.at("JOINTS_" + std::to_string(s))));
    W.push_back(read_accessor(m, prim.attributes.at("WEIGHTS_" + std::to_string(s))));
  }
  e.vertices.resize(V, 3);
  for (size_t v = 0; v < V; ++v) {
    Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
    for (size_t s = 0; s < J.size(); ++s)
      for (int c = 0; c < 4; ++c) M += W[s][4 * v + c] * joint_matrix[static_cast<size_t>(J[s][4 * v + c])];
    e.vertices.row(v) = (M * Eigen::Vector4d(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2], 1.0)).head<3>().transpose();
  }
  return e;
}

// The glTF pose at frames `frames` against body::forward (no pose correctives: the glTF has none).
void expect_matches_forward(const tinygltf::Model& g, const BodyModel& b, const Motion& m, std::vector<int> frames,
                            double tol = 1e-4) {
  body::ForwardOptions fo;
  fo.pose_correctives = false;
  const body::BodyOutput ref = body::forward(b, m.poses, m.transl, m.betas, fo);
  for (int f : frames) {
    SCOPED_TRACE("frame " + std::to_string(f));
    const Evaluated e = evaluate(g, f);
    double joint_err = 0, vert_err = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      const int n = node_named(g, body::kJointNames[j]);
      const Eigen::Vector3d got = e.global[n].topRightCorner<3, 1>();
      const Eigen::Vector3d want = ref.joints.row(f).segment<3>(3 * j).transpose().cast<double>();
      joint_err = std::max(joint_err, (got - want).norm());
    }
    for (int v = 0; v < b.num_vertices(); ++v) {
      const Eigen::Vector3d want = ref.vertices.row(f).segment<3>(3 * v).transpose().cast<double>();
      vert_err = std::max(vert_err, (e.vertices.row(v).transpose() - want).norm());
    }
    EXPECT_LT(joint_err, tol);
    EXPECT_LT(vert_err, tol);
    if (getenv("IMOS_GLTF_TEST_VERBOSE"))
      std::cout << "[ info ] frame " << f << ": max joint error " << joint_err << " m, vertex " << vert_err << " m\n";
  }
}

TEST(GltfExportTest, StructureNamesSkinAndKeyTimes) {
  TempDir dir;
  const BodyModel b = random_body(dir, 300, false, 1);
  const Motion m = random_motion(12, 2, 24.0f);
  const TriMesh obj = tetrahedron();
  GltfExportOptions opt;
  opt.object_mesh = &obj;
  const std::string path = dir.file("out.glb");
  export_gltf(m, b, path, opt);
  EXPECT_EQ(dir.entries().size(), 2u) << "only the body file and out.glb";  // no temporary left

  const tinygltf::Model g = load_glb(path);
  ASSERT_EQ(g.nodes.size(), size_t(1 + kNumJoints + 2));  // root, 55 joints, body, object
  EXPECT_EQ(g.nodes[0].name, "root");
  EXPECT_TRUE(g.nodes[0].translation.empty() && g.nodes[0].rotation.empty());
  EXPECT_EQ(g.nodes[0].children, std::vector<int>{node_named(g, "pelvis")});
  for (int j = 0; j < kNumJoints; ++j) {
    const int n = node_named(g, body::kJointNames[j]);
    ASSERT_GE(n, 0) << body::kJointNames[j];
    EXPECT_TRUE(g.nodes[n].rotation.empty()) << "joints have no rest rotation";
    const int p = b.parents[j];
    const int parent_node = p < 0 ? 0 : node_named(g, body::kJointNames[p]);
    const auto& ch = g.nodes[parent_node].children;
    EXPECT_NE(std::find(ch.begin(), ch.end(), n), ch.end()) << body::kJointNames[j] << " under its parent";
  }
  const int body_node = node_named(g, "body"), object_node = node_named(g, "cup");
  ASSERT_GE(body_node, 0);
  ASSERT_GE(object_node, 0);
  EXPECT_EQ(g.scenes.at(0).nodes, (std::vector<int>{0, body_node, object_node}));
  EXPECT_TRUE(g.nodes[body_node].translation.empty() && g.nodes[body_node].rotation.empty());

  ASSERT_EQ(g.skins.size(), 1u);
  EXPECT_EQ(g.skins[0].joints.size(), size_t(kNumJoints));
  EXPECT_EQ(g.accessors.at(g.skins[0].inverseBindMatrices).count, size_t(kNumJoints));
  EXPECT_EQ(g.nodes[body_node].skin, 0);
  const auto& prim = g.meshes.at(g.nodes[body_node].mesh).primitives.at(0);
  EXPECT_EQ(g.accessors.at(prim.attributes.at("POSITION")).count, size_t(b.num_vertices()));
  EXPECT_EQ(g.accessors.at(prim.attributes.at("POSITION")).minValues.size(), 3u);
  EXPECT_EQ(g.accessors.at(prim.attributes.at("POSITION")).maxValues.size(), 3u);
  EXPECT_EQ(prim.attributes.count("JOINTS_0"), 1u);
  EXPECT_EQ(prim.attributes.count("JOINTS_1"), 0u) << "the random body has 2 influences per vertex";
  EXPECT_EQ(g.accessors.at(prim.indices).count, size_t(3 * b.faces.rows()));

  // The shape is baked into the vertices.
  const RowMatrixX3f shaped = body::shaped_vertices(b, m.betas);
  const std::vector<double> pos = read_accessor(g, prim.attributes.at("POSITION"));
  for (int v = 0; v < b.num_vertices(); ++v)
    for (int c = 0; c < 3; ++c) ASSERT_EQ(pos[3 * v + c], double(shaped(v, c)));

  ASSERT_EQ(g.animations.size(), 1u);
  const auto& anim = g.animations[0];
  EXPECT_EQ(anim.name, "drink_cup");
  EXPECT_EQ(anim.channels.size(), size_t(1 + kNumJoints + 2));  // pelvis translation, 55 rotations, object R, t
  int rotations = 0, translations = 0;
  for (const auto& ch : anim.channels) {
    (ch.target_path == "rotation" ? rotations : translations)++;
    EXPECT_NE(ch.target_node, body_node) << "the skinned mesh node is not animated";
    const auto& s = anim.samplers.at(ch.sampler);
    EXPECT_EQ(s.interpolation, "LINEAR");
    EXPECT_EQ(g.accessors.at(s.output).count, size_t(m.num_frames()));
    const auto& in = g.accessors.at(s.input);
    ASSERT_EQ(in.count, size_t(m.num_frames()));
    ASSERT_EQ(in.minValues.size(), 1u);
    ASSERT_EQ(in.maxValues.size(), 1u);
    EXPECT_EQ(in.minValues[0], 0.0);
    EXPECT_FLOAT_EQ(in.maxValues[0], (m.num_frames() - 1) / 24.0f);
    const std::vector<double> t = read_accessor(g, s.input);
    for (int f = 0; f < m.num_frames(); ++f) EXPECT_FLOAT_EQ(t[f], f / 24.0f);
  }
  EXPECT_EQ(rotations, kNumJoints + 1);
  EXPECT_EQ(translations, 2);
  EXPECT_EQ(anim.extras.Get("intent").Get<std::string>(), "drink");
  EXPECT_EQ(anim.extras.Get("object_name").Get<std::string>(), "cup");
  EXPECT_EQ(anim.extras.Get("seed").GetNumberAsInt(), 2);
  EXPECT_EQ(anim.extras.Get("betas").ArrayLen(), size_t(kNumBetas));
}

TEST(GltfExportTest, PoseReproducesBodyForward) {
  TempDir dir;
  const BodyModel b = random_body(dir, 400, false, 3);
  const Motion m = random_motion(20, 4);
  const TriMesh obj = tetrahedron();
  GltfExportOptions opt;
  opt.object_mesh = &obj;
  const std::string path = dir.file("pose.glb");
  export_gltf(m, b, path, opt);
  const tinygltf::Model g = load_glb(path);
  expect_matches_forward(g, b, m, {0, 7, 19});

  // Rotation keys are unit quaternions, consecutive ones in the same hemisphere.
  for (const auto& ch : g.animations[0].channels) {
    if (ch.target_path != "rotation") continue;
    const std::vector<double> q = read_accessor(g, g.animations[0].samplers[ch.sampler].output);
    for (int f = 0; f < m.num_frames(); ++f) {
      const Eigen::Vector4d qf(q[4 * f], q[4 * f + 1], q[4 * f + 2], q[4 * f + 3]);
      EXPECT_NEAR(qf.norm(), 1.0, 1e-6);
      if (f > 0) EXPECT_GE(qf.dot(Eigen::Vector4d(q[4 * f - 4], q[4 * f - 3], q[4 * f - 2], q[4 * f - 1])), 0.0);
    }
  }

  // The object node carries object_rotation / object_translation.
  const int on = node_named(g, "cup");
  for (int f : {0, 11, 19}) {
    const Evaluated e = evaluate(g, f);
    const Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(
                                  m.object_rotation.row(f).data()).cast<double>();
    EXPECT_LT((e.global[on].topLeftCorner<3, 3>() - R).cwiseAbs().maxCoeff(), 1e-6) << "frame " << f;
    EXPECT_LT((e.global[on].topRightCorner<3, 1>() - m.object_translation.row(f).transpose().cast<double>()).norm(), 1e-6);
  }
}

TEST(GltfExportTest, MoreThanFourInfluencesUseASecondSet) {
  TempDir dir;
  BodyModel b = random_body(dir, 300, false, 5);
  densify_weights(b, 7, 6);
  const Motion m = random_motion(6, 7);
  const std::string path = dir.file("dense.glb");
  export_gltf(m, b, path);
  const tinygltf::Model g = load_glb(path);
  EXPECT_EQ(g.nodes.size(), size_t(1 + kNumJoints + 1)) << "no object mesh given: no object node";
  const auto& prim = g.meshes.at(0).primitives.at(0);
  ASSERT_EQ(prim.attributes.count("JOINTS_1"), 1u);
  ASSERT_EQ(prim.attributes.count("WEIGHTS_1"), 1u);
  EXPECT_EQ(prim.attributes.count("JOINTS_2"), 0u);
  const std::vector<double> w0 = read_accessor(g, prim.attributes.at("WEIGHTS_0")),
                            w1 = read_accessor(g, prim.attributes.at("WEIGHTS_1"));
  const std::vector<double> j1 = read_accessor(g, prim.attributes.at("JOINTS_1"));
  for (int v = 0; v < b.num_vertices(); ++v) {
    double sum = 0;
    for (int c = 0; c < 4; ++c) sum += w0[4 * v + c] + w1[4 * v + c];
    EXPECT_NEAR(sum, 1.0, 2e-7 * 7);  // the validator's tolerance
    for (int c = 1; c < 4; ++c) EXPECT_GE(w0[4 * v + c - 1], w0[4 * v + c]) << "largest first";
    EXPECT_GE(w0[4 * v + 3], w1[4 * v]);
    EXPECT_EQ(w1[4 * v + 3], 0.0);  // 7 influences: the last slot is unused...
    EXPECT_EQ(j1[4 * v + 3], 0.0);  // ...and points at joint 0
  }
  expect_matches_forward(g, b, m, {0, 5});
}

TEST(GltfExportTest, PoseCorrectivesAreNotExported) {
  // A body with posedirs: the glTF matches body::forward without the correctives.
  TempDir dir;
  const BodyModel b = random_body(dir, 300, true, 8);
  ASSERT_TRUE(b.has_posedirs());
  const Motion m = random_motion(4, 9);
  const std::string path = dir.file("pd.glb");
  export_gltf(m, b, path);
  expect_matches_forward(load_glb(path), b, m, {0, 3});
}

TEST(GltfExportTest, OneFrameMotionAndNamingFallbacks) {
  TempDir dir;
  const BodyModel b = random_body(dir, 200, false, 10);
  Motion m = random_motion(1, 11);
  m.intent.clear();
  m.object_name.clear();
  const TriMesh obj = tetrahedron();
  GltfExportOptions opt;
  opt.object_mesh = &obj;
  const std::string path = dir.file("one.glb");
  export_gltf(m, b, path, opt);
  tinygltf::Model g = load_glb(path);
  EXPECT_EQ(g.animations.at(0).name, "motion");
  EXPECT_GE(node_named(g, "object"), 0);
  for (const auto& s : g.animations[0].samplers) EXPECT_EQ(s.interpolation, "STEP");
  expect_matches_forward(g, b, m, {0});

  opt.object_name = "mug";
  m.intent = "pour";
  export_gltf(m, b, path, opt);  // replaces the file
  g = load_glb(path);
  EXPECT_EQ(g.animations.at(0).name, "pour_mug");
  EXPECT_GE(node_named(g, "mug"), 0);
}

TEST(GltfExportTest, DefaultBodyExports) {
  const BodyModel b = body::load_body_model(body::default_body_path());
  TempDir dir;
  Motion m = random_motion(90, 12);
  m.poses *= 0.5f;
  const std::string path = dir.file("default.glb");
  export_gltf(m, b, path);
  const tinygltf::Model g = load_glb(path);
  std::cout << "[ info ] 90-frame export of the default body (" << b.num_vertices()
            << " vertices, no object): " << fs::file_size(path) << " bytes\n";
  expect_matches_forward(g, b, m, {0, 45, 89});
}

// ---- bad input ----------------------------------------------------------------------------

// export_gltf must throw an IoError whose message contains every fragment, and leave the
// directory as it was (no output, no temporary file; an existing file is kept unchanged).
void expect_export_error(const Motion& m, const BodyModel& b, const std::string& path,
                         const std::vector<std::string>& fragments, const GltfExportOptions& opt = {}) {
  const fs::path parent = fs::path(path).parent_path();
  std::vector<std::string> before;
  if (fs::is_directory(parent))
    for (const auto& e : fs::directory_iterator(parent)) before.push_back(e.path().filename().string());
  std::string old;
  if (fs::is_regular_file(path)) {
    std::ifstream in(path, std::ios::binary);
    old.assign(std::istreambuf_iterator<char>(in), {});
  }
  try {
    export_gltf(m, b, path, opt);
    ADD_FAILURE() << "expected an IoError for " << path;
  } catch (const IoError& e) {
    for (const auto& f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
  }
  std::vector<std::string> after;
  if (fs::is_directory(parent))
    for (const auto& e : fs::directory_iterator(parent)) after.push_back(e.path().filename().string());
  std::sort(before.begin(), before.end());
  std::sort(after.begin(), after.end());
  EXPECT_EQ(before, after) << "the directory changed";
  if (!old.empty()) {
    std::ifstream in(path, std::ios::binary);
    EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), old) << "the existing file changed";
  }
}

TEST(GltfExportTest, BadInputThrowsAndLeavesNoFile) {
  TempDir dir;
  const BodyModel b = random_body(dir, 200, false, 13);
  const Motion good = random_motion(5, 14);
  const std::string path = dir.file("bad.glb");

  Motion nan = good;
  nan.poses(2, 40) = std::numeric_limits<float>::quiet_NaN();
  expect_export_error(nan, b, path, {"bad.glb", "'poses'", "NaN"});

  Motion shape = good;
  shape.poses = RowMatrixXf::Zero(5, 3 * 52);  // 52 joints: SMPL-H, not SMPL-X
  expect_export_error(shape, b, path, {"bad.glb", "'poses'", "(F,55,3)"});

  Motion transl = good;
  transl.transl = RowMatrixX3f::Zero(4, 3);
  expect_export_error(transl, b, path, {"bad.glb", "'transl'"});

  Motion fps = good;
  fps.fps = 0;
  expect_export_error(fps, b, path, {"bad.glb", "'fps'"});

  Motion obj_nan = good;
  obj_nan.object_translation(1, 1) = std::numeric_limits<float>::infinity();
  expect_export_error(obj_nan, b, path, {"bad.glb", "'object_translation'"});

  BodyModel b52 = b;
  b52.weights = body::SparseRowMatrixf(b.num_vertices(), 52);
  expect_export_error(good, b52, path, {"bad.glb", "body", "'weights'"});

  TriMesh broken = tetrahedron();
  broken.F(2, 1) = 9;
  GltfExportOptions opt;
  opt.object_mesh = &broken;
  expect_export_error(good, b, path, {"bad.glb", "object mesh 'cup'", "out of range"}, opt);

  // Unwritable: a directory that does not exist, and a parent that is a regular file (root
  // ignores permission bits, so no chmod test).
  const std::string missing = dir.file("no_such_dir/x.glb");
  expect_export_error(good, b, missing, {"no_such_dir/x.glb", "cannot create"});
  EXPECT_FALSE(fs::exists(dir.file("no_such_dir")));
  std::ofstream(dir.file("plain_file")) << "x";
  expect_export_error(good, b, dir.file("plain_file/x.glb"), {"plain_file/x.glb"});
  // The path is a directory: rename() fails; the temporary is removed.
  fs::create_directories(dir.file("a_dir.glb"));
  expect_export_error(good, b, dir.file("a_dir.glb"), {"a_dir.glb", "cannot replace"});

  // A failed export keeps an existing file.
  export_gltf(good, b, path);
  expect_export_error(nan, b, path, {"'poses'"});
}

}  // namespace
}  // namespace imos::io
