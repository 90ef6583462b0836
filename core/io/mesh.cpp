#include "io/mesh.h"

#include <unistd.h>

#include <Eigen/Geometry>
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/MixedDecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace imos::io {
namespace {

using OmMesh = OpenMesh::TriMesh_ArrayKernelT<>;

constexpr unsigned kDecimateSeed = 20230501u;

// Lower-case extension with the dot (".obj"), or "" when there is none.
std::string extension_of(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

bool supported_extension(const std::string& ext) {
  return ext == ".obj" || ext == ".ply" || ext == ".stl" || ext == ".off";
}

void check_indices(const TriMesh& mesh, const char* what) {
  const int64_t nv = mesh.V.rows();
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t i = mesh.F(f, k);
      if (i < 0 || i >= nv) {
        throw std::invalid_argument(std::string(what) + ": face " + std::to_string(f) +
                                    " has vertex index " + std::to_string(i) + " outside [0, " +
                                    std::to_string(nv) + ")");
      }
    }
  }
}

// Builds the OpenMesh half-edge structure. OpenMesh refuses faces that would make the mesh
// non-manifold (add_face returns an invalid handle); `rejected` counts them.
OmMesh to_openmesh(const TriMesh& mesh, int64_t* rejected) {
  OmMesh om;
  om.reserve(mesh.V.rows(), 3 * mesh.F.rows(), mesh.F.rows());
  std::vector<OmMesh::VertexHandle> vh(mesh.V.rows());
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    vh[i] = om.add_vertex(OmMesh::Point(mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2)));
  }
  int64_t bad = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const int a = mesh.F(f, 0), b = mesh.F(f, 1), c = mesh.F(f, 2);
    if (a == b || b == c || a == c || !om.add_face(vh[a], vh[b], vh[c]).is_valid()) ++bad;
  }
  if (rejected) *rejected = bad;
  return om;
}

// Compacted arrays of a (garbage-collected) OpenMesh mesh: only vertices that some face uses.
TriMesh from_openmesh(OmMesh& om) {
  om.garbage_collection();
  std::vector<int32_t> remap(om.n_vertices(), -1);
  int32_t nv = 0;
  for (const auto f : om.faces()) {
    for (const auto v : om.fv_range(f)) {
      if (remap[v.idx()] < 0) remap[v.idx()] = 0;
    }
  }
  for (auto& r : remap) {
    if (r >= 0) r = nv++;
  }
  TriMesh out;
  out.V.resize(nv, 3);
  for (const auto v : om.vertices()) {
    if (remap[v.idx()] < 0) continue;
    const auto& p = om.point(v);
    out.V.row(remap[v.idx()]) << p[0], p[1], p[2];
  }
  out.F.resize(static_cast<Eigen::Index>(om.n_faces()), 3);
  Eigen::Index row = 0;
  for (const auto f : om.faces()) {
    int k = 0;
    for (const auto v : om.fv_range(f)) out.F(row, k++) = remap[v.idx()];
    ++row;
  }
  return out;
}

// Refuses collapses that would leave an edge longer than the per-vertex limit (optionally
// measured along a per-vertex axis). Vertex handles index the caller's arrays: the decimater
// does not renumber vertices before garbage collection.
template <class MeshT>
class ModEdgeLimitT : public OpenMesh::Decimater::ModBaseT<MeshT> {
 public:
  DECIMATING_MODULE(ModEdgeLimitT, MeshT, EdgeLimit);

  explicit ModEdgeLimitT(MeshT& mesh) : Base(mesh, true), mesh_(mesh) {}

  void set_limits(const DecimateOptions* options) { options_ = options; }

  float collapse_priority(const CollapseInfo& ci) override {
    const auto& iso = options_->max_edge_length;
    const auto& ax = options_->max_axial_length;
    const auto& a = options_->edge_axis;
    const int i1 = ci.v1.idx();
    for (const auto vh : mesh_.vv_range(ci.v0)) {
      if (vh == ci.v1) continue;
      const auto e = mesh_.point(vh) - ci.p1;
      for (const int k : {i1, vh.idx()}) {
        if (iso.size() && e.sqrnorm() > iso[k] * iso[k]) return Base::ILLEGAL_COLLAPSE;
        if (ax.size() && std::abs(e[0] * a(k, 0) + e[1] * a(k, 1) + e[2] * a(k, 2)) > ax[k]) {
          return Base::ILLEGAL_COLLAPSE;
        }
      }
    }
    return Base::LEGAL_COLLAPSE;
  }

 private:
  MeshT& mesh_;
  const DecimateOptions* options_ = nullptr;
};

// ---------------------------------------------------------------------------------------------
// Point-to-triangle distance and an AABB tree over triangles (for hausdorff_distance).

using Vec3 = Eigen::Vector3d;

// Squared distance from p to triangle (a, b, c): the closest-point regions of Ericson,
// "Real-Time Collision Detection", 5.1.5.
double point_triangle_sqdist(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return ap.squaredNorm();
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return bp.squaredNorm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    return (p - (a + v * ab)).squaredNorm();
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return cp.squaredNorm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    return (p - (a + w * ac)).squaredNorm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    return (p - (b + w * (c - b))).squaredNorm();
  }
  const double denom = 1.0 / (va + vb + vc);
  const double v = vb * denom, w = vc * denom;
  return (p - (a + ab * v + ac * w)).squaredNorm();
}

class TriangleTree {
 public:
  explicit TriangleTree(const TriMesh& m) : mesh_(m) {
    const Eigen::Index nf = m.F.rows();
    order_.resize(nf);
    std::iota(order_.begin(), order_.end(), 0);
    centroid_.resize(nf);
    for (Eigen::Index f = 0; f < nf; ++f) {
      centroid_[f] = (corner(f, 0) + corner(f, 1) + corner(f, 2)) / 3.0;
    }
    nodes_.reserve(2 * nf / kLeafSize + 2);
    build(0, static_cast<int>(nf));
  }

  double sqdist(const Vec3& p) const {
    double best = std::numeric_limits<double>::infinity();
    query(0, p, &best);
    return best;
  }

 private:
  static constexpr int kLeafSize = 8;
  struct Node {
    Eigen::AlignedBox3d box;
    int begin = 0, end = 0;     // triangle range in order_ (leaves)
    int left = -1, right = -1;  // children (inner nodes)
  };

  Vec3 corner(Eigen::Index f, int k) const {
    return mesh_.V.row(mesh_.F(f, k)).cast<double>().transpose();
  }

  int build(int begin, int end) {
    const int id = static_cast<int>(nodes_.size());
    nodes_.emplace_back();
    Eigen::AlignedBox3d box, cbox;
    for (int i = begin; i < end; ++i) {
      for (int k = 0; k < 3; ++k) box.extend(corner(order_[i], k));
      cbox.extend(centroid_[order_[i]]);
    }
    nodes_[id].box = box;
    nodes_[id].begin = begin;
    nodes_[id].end = end;
    if (end - begin <= kLeafSize) return id;
    // Median split on the longest axis of the centroids' box.
    int axis;
    cbox.sizes().maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](int x, int y) { return centroid_[x][axis] < centroid_[y][axis]; });
    const int l = build(begin, mid);
    const int r = build(mid, end);
    nodes_[id].left = l;
    nodes_[id].right = r;
    return id;
  }

  void query(int id, const Vec3& p, double* best) const {
    const Node& n = nodes_[id];
    if (n.left < 0) {
      for (int i = n.begin; i < n.end; ++i) {
        const int f = order_[i];
        *best = std::min(*best, point_triangle_sqdist(p, corner(f, 0), corner(f, 1), corner(f, 2)));
      }
      return;
    }
    // Visit the nearer child first so that the farther one is usually pruned.
    const double dl = nodes_[n.left].box.squaredExteriorDistance(p);
    const double dr = nodes_[n.right].box.squaredExteriorDistance(p);
    const int first = dl <= dr ? n.left : n.right, second = dl <= dr ? n.right : n.left;
    const double d_first = std::min(dl, dr), d_second = std::max(dl, dr);
    if (d_first < *best) query(first, p, best);
    if (d_second < *best) query(second, p, best);
  }

  const TriMesh& mesh_;
  std::vector<int> order_;
  std::vector<Vec3> centroid_;
  std::vector<Node> nodes_;
};

// Largest distance from a vertex of `from` to the surface of `to`.
double one_sided(const TriMesh& from, const TriMesh& to) {
  const TriangleTree tree(to);
  double worst = 0;
  for (Eigen::Index i = 0; i < from.V.rows(); ++i) {
    worst = std::max(worst, tree.sqdist(from.V.row(i).cast<double>().transpose()));
  }
  return std::sqrt(worst);
}

}  // namespace

TriMesh read_mesh(const std::string& path) {
  const std::string ext = extension_of(path);
  if (!supported_extension(ext)) {
    throw IoError(path + ": unknown mesh format '" + ext + "' (expected .obj, .ply, .stl or .off)");
  }
  {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw IoError(path + ": no such file");
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw IoError(path + ": cannot open file");
  }
  OmMesh om;
  OpenMesh::IO::Options opt;  // positions and faces only
  if (!OpenMesh::IO::read_mesh(om, path, opt)) {
    throw IoError(path + ": cannot read mesh (corrupt or not a " + ext.substr(1) + " file)");
  }
  TriMesh out = from_openmesh(om);
  if (out.F.rows() == 0) throw IoError(path + ": mesh has no triangles (empty or corrupt file)");
  if (!out.V.allFinite()) throw IoError(path + ": mesh has non-finite vertex positions");
  return out;
}

void write_mesh(const std::string& path, const TriMesh& mesh) {
  const std::string ext = extension_of(path);
  if (!supported_extension(ext)) {
    throw IoError(path + ": unknown mesh format '" + ext + "' (expected .obj, .ply, .stl or .off)");
  }
  check_indices(mesh, "write_mesh");
  int64_t rejected = 0;
  // Keep isolated vertices too: to_openmesh adds every vertex, OpenMesh writes all of them.
  OmMesh om = to_openmesh(mesh, &rejected);
  if (rejected > 0) {
    throw std::invalid_argument("write_mesh: " + std::to_string(rejected) +
                                " faces are degenerate or non-manifold and cannot be stored");
  }
  OpenMesh::IO::Options opt;
  if (ext == ".ply" || ext == ".stl") opt += OpenMesh::IO::Options::Binary;

  // Temporary file in the same directory, so that rename() is atomic and never crosses devices.
  const std::filesystem::path target(path);
  std::filesystem::path tmp = target;
  tmp += ".tmp" + std::to_string(::getpid());
  bool ok;
  {
    std::ofstream os(tmp, std::ios::binary | std::ios::trunc);
    if (!os) throw IoError(path + ": cannot create " + tmp.string());
    // 9 significant digits round-trip every float exactly.
    ok = OpenMesh::IO::write_mesh(om, os, ext, opt, 9);
    os.flush();
    ok = ok && os.good();
  }
  if (!ok) {
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot write mesh");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    throw IoError(path + ": cannot rename temporary file: " + ec.message());
  }
}

TriMesh decimate(const TriMesh& mesh, int target_vertices, const DecimateOptions& options) {
  if (target_vertices < 0) {
    throw std::invalid_argument("decimate: target_vertices must be >= 0, got " +
                                std::to_string(target_vertices));
  }
  check_indices(mesh, "decimate");
  const Eigen::Index nv = mesh.V.rows();
  auto check_size = [nv](Eigen::Index n, const char* what) {
    if (n != 0 && n != nv) {
      throw std::invalid_argument(std::string("decimate: ") + what + " has " + std::to_string(n) +
                                  " rows, expected one per vertex (" + std::to_string(nv) + ")");
    }
  };
  check_size(options.max_edge_length.size(), "max_edge_length");
  check_size(options.max_axial_length.size(), "max_axial_length");
  check_size(options.edge_axis.rows(), "edge_axis");
  if ((options.max_axial_length.size() != 0) != (options.edge_axis.rows() != 0)) {
    throw std::invalid_argument("decimate: max_axial_length and edge_axis go together");
  }
  int64_t rejected = 0;
  OmMesh om = to_openmesh(mesh, &rejected);
  if (rejected > 0) {
    throw std::invalid_argument("decimate: " + std::to_string(rejected) +
                                " faces are degenerate or non-manifold");
  }
  om.request_face_normals();
  om.update_face_normals();
  // The decimater releases the status flags it requested when it goes out of scope; holding our
  // own request keeps the "deleted" marks alive for garbage_collection() in from_openmesh().
  om.request_vertex_status();
  om.request_edge_status();
  om.request_halfedge_status();
  om.request_face_status();
  {
    // The mixed decimater does the first 80 % of the collapses by picking the best of a few
    // random candidates (no global heap, ~2x faster on marching-cubes meshes) and the rest
    // through the exact priority queue, so the final, visible collapses stay greedy (all of them
    // with options.exact: a fraction of 0 skips the random phase).
    OpenMesh::Decimater::MixedDecimaterT<OmMesh> dec(om);
    OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle quadric;
    OpenMesh::Decimater::ModNormalFlippingT<OmMesh>::Handle flipping;
    ModEdgeLimitT<OmMesh>::Handle limit;
    dec.add(quadric);
    dec.add(flipping);
    dec.module(quadric).unset_max_err();  // priority only: stop at the vertex count
    dec.module(flipping).set_max_normal_deviation(options.max_normal_deviation_deg);
    if (options.max_edge_length.size() != 0 || options.max_axial_length.size() != 0) {
      dec.add(limit);
      dec.module(limit).set_limits(&options);
    }
    if (!dec.initialize()) {
      throw std::runtime_error("decimate: OpenMesh decimater did not initialise");
    }
    // Count only referenced vertices: isolated ones are dropped by from_openmesh anyway.
    std::vector<char> used(om.n_vertices(), 0);
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      for (int k = 0; k < 3; ++k) used[mesh.F(f, k)] = 1;
    }
    const size_t n_used = std::count(used.begin(), used.end(), 1);
    const size_t isolated = om.n_vertices() - n_used;
    if (static_cast<size_t>(target_vertices) < n_used) {
      // OpenMesh's random sampling draws from rand(): a fixed seed makes the result
      // reproducible (same input, same output), as the committed body asset requires.
      std::srand(kDecimateSeed);
      dec.decimate_to(static_cast<size_t>(target_vertices) + isolated, options.exact ? 0.f : 0.8f);
    }
  }
  return from_openmesh(om);
}

double hausdorff_distance(const TriMesh& a, const TriMesh& b) {
  if (a.F.rows() == 0 || b.F.rows() == 0) {
    throw std::invalid_argument("hausdorff_distance: both meshes need at least one triangle");
  }
  check_indices(a, "hausdorff_distance");
  check_indices(b, "hausdorff_distance");
  // Only vertices that some face uses stand for the surface.
  auto referenced = [](const TriMesh& m) {
    std::vector<char> used(m.V.rows(), 0);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
      for (int k = 0; k < 3; ++k) used[m.F(f, k)] = 1;
    }
    TriMesh r;
    r.V.resize(std::count(used.begin(), used.end(), 1), 3);
    Eigen::Index row = 0;
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
      if (used[i]) r.V.row(row++) = m.V.row(i);
    }
    return r;
  };
  return std::max(one_sided(referenced(a), b), one_sided(referenced(b), a));
}

}  // namespace imos::io
