#include "io/gltf_export.h"

// Only the declarations: the implementation is Debian's libtinygltf.so (built from this header
// with nlohmann-json and stb), so no translation unit here defines TINYGLTF_IMPLEMENTATION.
#include <tiny_gltf.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <utility>
#include <vector>

#include "body/body_model.h"
#include "body/joint_names.h"
#include "io/atomic_file.h"
#include "math/rotation.h"

namespace imos::io {

namespace {

constexpr int kJointNode0 = 1;            // node 0 is `root`, nodes 1..55 the SMPL-X joints
constexpr int kInfluencesPerSet = 4;      // glTF: JOINTS_n / WEIGHTS_n are VEC4

[[noreturn]] void fail(const std::string& path, const std::string& what) { throw IoError(path + ": " + what); }

// ---- binary buffer --------------------------------------------------------------------------

// Appends data to buffers[0] and creates one bufferView (4-byte aligned) and one accessor per
// array, so that no bufferView is shared (no byteStride needed).
class BufferWriter {
 public:
  explicit BufferWriter(tinygltf::Model& model) : model_(model) {
    if (model_.buffers.empty()) model_.buffers.emplace_back();
  }

  /// `count` elements of `type` (TINYGLTF_TYPE_*) with `component_type` components; `target` is
  /// the bufferView target (0 for none). Returns the accessor index.
  int add(const void* data, size_t count, int component_type, int type, int target,
          std::vector<double> min = {}, std::vector<double> max = {}) {
    std::vector<unsigned char>& bytes = model_.buffers[0].data;
    while (bytes.size() % 4) bytes.push_back(0);
    const size_t size = count * tinygltf::GetComponentSizeInBytes(component_type) *
                        tinygltf::GetNumComponentsInType(type);
    tinygltf::BufferView view;
    view.buffer = 0;
    view.byteOffset = bytes.size();
    view.byteLength = size;
    view.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    bytes.insert(bytes.end(), p, p + size);
    model_.bufferViews.push_back(view);

    tinygltf::Accessor a;
    a.bufferView = static_cast<int>(model_.bufferViews.size()) - 1;
    a.componentType = component_type;
    a.type = type;
    a.count = count;
    a.minValues = std::move(min);
    a.maxValues = std::move(max);
    model_.accessors.push_back(std::move(a));
    return static_cast<int>(model_.accessors.size()) - 1;
  }

  /// Float VECn / SCALAR data, `n` floats per element; with `bounds`, the accessor gets the
  /// per-component min and max (the validator requires them on POSITION and animation inputs).
  int add_floats(const std::vector<float>& v, int n, int type, int target, bool bounds) {
    const size_t count = v.size() / n;
    std::vector<double> lo, hi;
    if (bounds) {
      lo.assign(n, std::numeric_limits<double>::infinity());
      hi.assign(n, -std::numeric_limits<double>::infinity());
      for (size_t i = 0; i < count; ++i)
        for (int c = 0; c < n; ++c) {
          lo[c] = std::min(lo[c], double(v[i * n + c]));
          hi[c] = std::max(hi[c], double(v[i * n + c]));
        }
    }
    return add(v.data(), count, TINYGLTF_COMPONENT_TYPE_FLOAT, type, target, std::move(lo), std::move(hi));
  }

 private:
  tinygltf::Model& model_;
};

// ---- meshes ---------------------------------------------------------------------------------

// Area-weighted vertex normals (the cross products summed, then normalised); a vertex that no
// non-degenerate face touches gets +Y so that every normal is a unit vector (validator rule).
std::vector<float> vertex_normals(const RowMatrixX3f& V, const RowMatrixX3i& F) {
  std::vector<double> acc(3 * size_t(V.rows()), 0.0);
  for (int f = 0; f < F.rows(); ++f) {
    const Eigen::Vector3d a = V.row(F(f, 0)).cast<double>(), b = V.row(F(f, 1)).cast<double>(),
                          c = V.row(F(f, 2)).cast<double>();
    const Eigen::Vector3d n = (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k)
      for (int i = 0; i < 3; ++i) acc[3 * size_t(F(f, k)) + i] += n(i);
  }
  std::vector<float> out(acc.size());
  for (int v = 0; v < V.rows(); ++v) {
    Eigen::Vector3d n(acc[3 * v], acc[3 * v + 1], acc[3 * v + 2]);
    const double len = n.norm();
    n = len > 1e-20 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::UnitY();
    for (int i = 0; i < 3; ++i) out[3 * v + i] = static_cast<float>(n(i));
  }
  return out;
}

// POSITION (with bounds), NORMAL and the triangle indices (uint16 when every index fits below
// the primitive-restart value 65535, else uint32) of one primitive.
tinygltf::Primitive mesh_primitive(BufferWriter& buf, const RowMatrixX3f& V, const RowMatrixX3i& F, int material) {
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.material = material;
  std::vector<float> pos(V.data(), V.data() + V.size());
  prim.attributes["POSITION"] = buf.add_floats(pos, 3, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER, true);
  prim.attributes["NORMAL"] =
      buf.add_floats(vertex_normals(V, F), 3, TINYGLTF_TYPE_VEC3, TINYGLTF_TARGET_ARRAY_BUFFER, false);
  const size_t n = size_t(F.size());
  if (V.rows() <= 65535) {
    std::vector<uint16_t> idx(n);
    for (size_t i = 0; i < n; ++i) idx[i] = static_cast<uint16_t>(F.data()[i]);
    prim.indices = buf.add(idx.data(), n, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_SCALAR,
                           TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  } else {
    std::vector<uint32_t> idx(F.data(), F.data() + n);
    prim.indices = buf.add(idx.data(), n, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                           TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  }
  return prim;
}

// The LBS weights as JOINTS_n / WEIGHTS_n attribute sets.
//
// Every non-zero weight is kept: as many VEC4 sets as the vertex with the most influences
// needs (JOINTS_1 / WEIGHTS_1 only when some vertex has more than 4). Dropping all but the top
// 4 would break the contract that the glTF pose reproduces body::forward (SMPL-X vertices near
// the shoulders and hips have more than 4 influences). Each vertex's influences are sorted by
// weight, largest first, so set 0 holds the 4 largest: a client that reads only JOINTS_0 /
// WEIGHTS_0 (three.js does, then renormalises) gets the usual "top 4, renormalised" skin.
// The weights are renormalised to sum to 1 in double precision, and the largest takes the
// float rounding residue, so that the sum over all sets is 1 to within one float rounding
// (the validator allows 2e-7 per non-zero weight). Unused slots are joint 0 with weight 0.
void add_skin_attributes(BufferWriter& buf, const body::BodyModel& body, tinygltf::Primitive& prim) {
  const int V = body.num_vertices();
  std::vector<std::vector<std::pair<float, int>>> infl(V);
  size_t most = 1;
  for (int v = 0; v < V; ++v) {
    for (body::SparseRowMatrixf::InnerIterator it(body.weights, v); it; ++it) {
      if (it.value() < -1e-6f)
        fail(body.path, "key 'weights': negative weight " + std::to_string(it.value()) + " at vertex " +
                            std::to_string(v) + " (glTF skin weights must be >= 0)");
      if (it.value() > 0) infl[v].emplace_back(it.value(), static_cast<int>(it.col()));
    }
    if (infl[v].empty()) fail(body.path, "key 'weights': vertex " + std::to_string(v) + " has no weight");
    std::sort(infl[v].begin(), infl[v].end(),
              [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
    most = std::max(most, infl[v].size());
  }
  const size_t sets = (most + kInfluencesPerSet - 1) / kInfluencesPerSet;
  std::vector<std::vector<uint8_t>> joints(sets, std::vector<uint8_t>(size_t(V) * 4, 0));
  std::vector<std::vector<float>> weights(sets, std::vector<float>(size_t(V) * 4, 0.0f));
  for (int v = 0; v < V; ++v) {
    auto& in = infl[v];
    double sum = 0;
    for (const auto& [w, j] : in) sum += w;
    std::vector<float> w(in.size());
    double rest = 0;
    for (size_t i = 1; i < in.size(); ++i) rest += (w[i] = static_cast<float>(in[i].first / sum));
    w[0] = static_cast<float>(1.0 - rest);
    for (size_t i = 0; i < in.size(); ++i) {
      const size_t s = i / kInfluencesPerSet, slot = size_t(v) * 4 + i % kInfluencesPerSet;
      joints[s][slot] = static_cast<uint8_t>(in[i].second);
      weights[s][slot] = w[i];
    }
  }
  for (size_t s = 0; s < sets; ++s) {
    prim.attributes["JOINTS_" + std::to_string(s)] =
        buf.add(joints[s].data(), size_t(V), TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_TYPE_VEC4,
                TINYGLTF_TARGET_ARRAY_BUFFER);
    prim.attributes["WEIGHTS_" + std::to_string(s)] =
        buf.add_floats(weights[s], 4, TINYGLTF_TYPE_VEC4, TINYGLTF_TARGET_ARRAY_BUFFER, false);
  }
}

int add_material(tinygltf::Model& model, const std::string& name, std::vector<double> rgba, double roughness) {
  tinygltf::Material m;
  m.name = name;
  m.pbrMetallicRoughness.baseColorFactor = std::move(rgba);
  m.pbrMetallicRoughness.metallicFactor = 0.0;
  m.pbrMetallicRoughness.roughnessFactor = roughness;
  model.materials.push_back(std::move(m));
  return static_cast<int>(model.materials.size()) - 1;
}

// ---- animation ------------------------------------------------------------------------------

// Quaternions of consecutive frames are kept in the same hemisphere (q and -q are the same
// rotation), so that a LINEAR (slerp) sampler always turns the short way between keys, in any
// client. The imos convention w >= 0 is therefore not kept here.
void push_quaternion(std::vector<float>& out, Eigen::Quaterniond q) {
  q.normalize();
  const size_t n = out.size();
  if (n >= 4) {
    const double dot = out[n - 4] * q.x() + out[n - 3] * q.y() + out[n - 2] * q.z() + out[n - 1] * q.w();
    if (dot < 0) q.coeffs() = -q.coeffs();
  }
  // glTF stores rotations as (x, y, z, w); Eigen's coeffs() is the same order.
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<float>(q.coeffs()(i)));
}

class AnimationWriter {
 public:
  AnimationWriter(BufferWriter& buf, tinygltf::Animation& anim, int times, const std::string& interpolation)
      : buf_(buf), anim_(anim), times_(times), interpolation_(interpolation) {}

  void channel(int node, const std::string& path, const std::vector<float>& values) {
    const bool rotation = path == "rotation";
    tinygltf::AnimationSampler s;
    s.input = times_;
    s.output = buf_.add_floats(values, rotation ? 4 : 3, rotation ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3, 0, false);
    s.interpolation = interpolation_;
    anim_.samplers.push_back(std::move(s));
    tinygltf::AnimationChannel c;
    c.sampler = static_cast<int>(anim_.samplers.size()) - 1;
    c.target_node = node;
    c.target_path = path;
    anim_.channels.push_back(std::move(c));
  }

 private:
  BufferWriter& buf_;
  tinygltf::Animation& anim_;
  int times_;
  std::string interpolation_;
};

std::string animation_name(const std::string& intent, const std::string& object) {
  if (!intent.empty() && !object.empty()) return intent + "_" + object;
  if (!intent.empty()) return intent;
  if (!object.empty()) return object;
  return "motion";
}

tinygltf::Value motion_extras(const Motion& m) {
  tinygltf::Value::Object o;
  o["intent"] = tinygltf::Value(m.intent);
  o["object_name"] = tinygltf::Value(m.object_name);
  if (m.seed >= std::numeric_limits<int>::min() && m.seed <= std::numeric_limits<int>::max())
    o["seed"] = tinygltf::Value(static_cast<int>(m.seed));
  else
    o["seed"] = tinygltf::Value(static_cast<double>(m.seed));
  o["fps"] = tinygltf::Value(static_cast<double>(m.fps));
  tinygltf::Value::Array b;
  for (int i = 0; i < m.betas.size(); ++i) b.emplace_back(static_cast<double>(m.betas(i)));
  o["betas"] = tinygltf::Value(std::move(b));
  return tinygltf::Value(std::move(o));
}

// ---- checks ---------------------------------------------------------------------------------

void check_object_mesh(const TriMesh& mesh, const std::string& path, const std::string& name) {
  const std::string where = "object mesh '" + name + "': ";
  if (mesh.V.rows() < 1 || mesh.F.rows() < 1) fail(path, where + "expected #V > 0 vertices and #F > 0 faces");
  if (!mesh.V.allFinite()) fail(path, where + "vertex positions contain NaN or inf");
  if (mesh.F.minCoeff() < 0 || mesh.F.maxCoeff() >= mesh.V.rows())
    fail(path, where + "face index out of range [0," + std::to_string(mesh.V.rows()) + ")");
}

// ---- file -----------------------------------------------------------------------------------

}  // namespace

void export_gltf(const Motion& motion, const body::BodyModel& body, const std::string& path,
                 const GltfExportOptions& options) {
  motion.validate(path);
  try {
    body.validate();
  } catch (const IoError& e) {
    fail(path, std::string("body model does not fit the 55-joint motion: ") + e.what());
  }
  // The object's label (animation name) and node name.
  const std::string object_label = options.object_name.empty() ? motion.object_name : options.object_name;
  const std::string object_node_name = object_label.empty() ? "object" : object_label;
  if (options.object_mesh) check_object_mesh(*options.object_mesh, path, object_node_name);
  const int F = motion.num_frames();

  // The shaped rest pose: the same v_shaped and J = J_regressor . v_shaped as body::forward.
  const RowMatrixX3f shaped = body::shaped_vertices(body, motion.betas);
  const RowMatrixX3f J = body.J_regressor * shaped;

  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "imos (core/io/gltf_export, tinygltf)";
  BufferWriter buf(model);

  // Nodes: root, the 55 joints, the body mesh node, the object node.
  model.nodes.resize(kJointNode0 + kNumJoints);
  model.nodes[0].name = "root";
  for (int j = 0; j < kNumJoints; ++j) {
    tinygltf::Node& n = model.nodes[kJointNode0 + j];
    n.name = body::kJointNames[j];
    const int p = body.parents[j];
    Eigen::Vector3d off = J.row(j).transpose().cast<double>();
    if (p >= 0) off -= J.row(p).transpose().cast<double>();
    n.translation = {off.x(), off.y(), off.z()};
    (p < 0 ? model.nodes[0] : model.nodes[kJointNode0 + p]).children.push_back(kJointNode0 + j);
  }

  // Skin: the 55 joints; inverse bind matrices undo the rest joint positions (the rest global
  // transform of joint j is the translation by J_j), column-major 4x4 as glTF stores them.
  tinygltf::Skin skin;
  skin.name = "smplx";
  skin.skeleton = 0;
  std::vector<float> ibm(16 * size_t(kNumJoints), 0.0f);
  for (int j = 0; j < kNumJoints; ++j) {
    skin.joints.push_back(kJointNode0 + j);
    float* m = ibm.data() + 16 * j;
    m[0] = m[5] = m[10] = m[15] = 1.0f;
    for (int c = 0; c < 3; ++c) m[12 + c] = -J(j, c);
  }
  skin.inverseBindMatrices = buf.add(ibm.data(), kNumJoints, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, 0);
  model.skins.push_back(std::move(skin));

  // The body mesh: shaped vertices, rest normals, triangles and the skin weights.
  {
    tinygltf::Mesh mesh;
    mesh.name = "body";
    const int material = add_material(model, "skin", {0.80, 0.62, 0.52, 1.0}, 0.7);
    tinygltf::Primitive prim = mesh_primitive(buf, shaped, body.faces, material);
    add_skin_attributes(buf, body, prim);
    mesh.primitives.push_back(std::move(prim));
    model.meshes.push_back(std::move(mesh));
    tinygltf::Node n;
    n.name = "body";
    n.mesh = 0;
    n.skin = 0;
    model.nodes.push_back(std::move(n));
  }
  const int body_node = static_cast<int>(model.nodes.size()) - 1;

  int object_node = -1;
  if (options.object_mesh) {
    tinygltf::Mesh mesh;
    mesh.name = object_node_name;
    const int material = add_material(model, "object", {0.55, 0.60, 0.70, 1.0}, 0.5);
    mesh.primitives.push_back(mesh_primitive(buf, options.object_mesh->V, options.object_mesh->F, material));
    model.meshes.push_back(std::move(mesh));
    tinygltf::Node n;
    n.name = object_node_name;
    n.mesh = static_cast<int>(model.meshes.size()) - 1;
    // The default (unanimated) placement is frame 0.
    const Eigen::Matrix3d R0 = Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(
                                   motion.object_rotation.row(0).data()).cast<double>();
    const Eigen::Quaterniond q0 = math::quaternion_from_matrix<double>(R0).normalized();
    n.rotation = {q0.x(), q0.y(), q0.z(), q0.w()};
    n.translation = {motion.object_translation(0, 0), motion.object_translation(0, 1), motion.object_translation(0, 2)};
    model.nodes.push_back(std::move(n));
    object_node = static_cast<int>(model.nodes.size()) - 1;
  }

  // The animation. Keys at t = f / fps; one frame holds still (STEP).
  tinygltf::Animation anim;
  anim.name = animation_name(motion.intent, object_label);
  anim.extras = motion_extras(motion);
  std::vector<float> times(F);
  for (int f = 0; f < F; ++f) times[f] = static_cast<float>(double(f) / double(motion.fps));
  for (int f = 1; f < F; ++f)
    if (!(times[f] > times[f - 1]))
      fail(path, "key 'fps': " + std::to_string(motion.fps) + " frames per second over " + std::to_string(F) +
                     " frames gives key times that are not strictly increasing in float32");
  const int time_acc = buf.add_floats(times, 1, TINYGLTF_TYPE_SCALAR, 0, true);
  AnimationWriter aw(buf, anim, time_acc, F > 1 ? "LINEAR" : "STEP");

  // The pelvis translation first (it is the root motion), then a rotation per joint.
  {
    std::vector<float> t(3 * size_t(F));
    for (int f = 0; f < F; ++f)
      for (int c = 0; c < 3; ++c) t[3 * f + c] = J(0, c) + motion.transl(f, c);  // as body::forward
    aw.channel(kJointNode0, "translation", t);
  }
  for (int j = 0; j < kNumJoints; ++j) {
    std::vector<float> q;
    q.reserve(4 * size_t(F));
    for (int f = 0; f < F; ++f) {
      const Eigen::Vector3d r = motion.poses.row(f).segment<3>(3 * j).transpose().cast<double>();
      push_quaternion(q, math::quaternion_from_axis_angle<double>(r));
    }
    aw.channel(kJointNode0 + j, "rotation", q);
  }
  if (object_node >= 0) {
    std::vector<float> q, t(motion.object_translation.data(), motion.object_translation.data() + 3 * size_t(F));
    q.reserve(4 * size_t(F));
    for (int f = 0; f < F; ++f) {
      const Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<float, 3, 3, Eigen::RowMajor>>(
                                    motion.object_rotation.row(f).data()).cast<double>();
      push_quaternion(q, math::quaternion_from_matrix<double>(R));
    }
    aw.channel(object_node, "rotation", q);
    aw.channel(object_node, "translation", t);
  }
  model.animations.push_back(std::move(anim));

  tinygltf::Scene scene;
  scene.name = "imos";
  scene.nodes = {0, body_node};
  if (object_node >= 0) scene.nodes.push_back(object_node);
  model.scenes.push_back(std::move(scene));
  model.defaultScene = 0;

  std::ostringstream out;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, false, true) || !out)
    fail(path, "cannot serialise the glTF model");
  const std::string bytes = out.str();
  write_file_atomically(path, bytes.data(), bytes.size());
}

}  // namespace imos::io
