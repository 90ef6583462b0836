#include "io/mesh_query.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <cmath>
#include <limits>
#include <mutex>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "math/parallel_for.h"

namespace imos::io {
namespace {

using Vec3 = Eigen::Vector3d;
constexpr int kLeafSize = 4;
// Below this many query points the batched forms run on the calling thread.
constexpr int64_t kMinChunk = 256;
// Below this many faces (or vertices) per thread the index is built on the calling thread.
constexpr int64_t kMinBuildChunk = 4096;

// Closest point on triangle (a, b, c) to p, with the feature it lies on and its barycentric
// coordinates: the Voronoi regions of Ericson, "Real-Time Collision Detection", 5.1.5.
template <class Feature>
void closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* q,
                         Vec3* bary, Feature* feature) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    *q = a, *bary = Vec3(1, 0, 0), *feature = Feature::kV0;
    return;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    *q = b, *bary = Vec3(0, 1, 0), *feature = Feature::kV1;
    return;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double v = d1 / (d1 - d3);
    *q = a + v * ab, *bary = Vec3(1 - v, v, 0), *feature = Feature::kE01;
    return;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    *q = c, *bary = Vec3(0, 0, 1), *feature = Feature::kV2;
    return;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double w = d2 / (d2 - d6);
    *q = a + w * ac, *bary = Vec3(1 - w, 0, w), *feature = Feature::kE20;
    return;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    *q = b + w * (c - b), *bary = Vec3(0, 1 - w, w), *feature = Feature::kE12;
    return;
  }
  const double sum = va + vb + vc;
  if (!(sum > 0)) {  // degenerate (zero-area) triangle: fall back to its first vertex
    *q = a, *bary = Vec3(1, 0, 0), *feature = Feature::kV0;
    return;
  }
  const double v = vb / sum, w = vc / sum;
  *q = a + ab * v + ac * w, *bary = Vec3(1 - v - w, v, w), *feature = Feature::kFace;
}

// Interior angle at corner p of triangle (p, q, r), radians.
double corner_angle(const Vec3& p, const Vec3& q, const Vec3& r) {
  const Vec3 u = q - p, v = r - p;
  return std::atan2(u.cross(v).norm(), u.dot(v));
}

// Moller-Trumbore: the ray parameter s of the ray o + s d through triangle t, or -1 when it
// misses (or runs parallel to it).
double ray_triangle(const Vec3& o, const Vec3& d, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-14) return -1;
  const Vec3 tv = o - a;
  const double u = tv.dot(p) / det;
  if (u < 0 || u > 1) return -1;
  const Vec3 q = tv.cross(e1);
  const double v = d.dot(q) / det;
  if (v < 0 || u + v > 1) return -1;
  return e2.dot(q) / det;
}

// Whether the ray o + s d, s >= 0, meets the box grown by `margin` (slabs; a zero direction
// component passes when o lies in that slab).
bool ray_meets_box(const Vec3& o, const Vec3& d, const Eigen::AlignedBox3d& box, double margin) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double lo = box.min()(k) - margin, hi = box.max()(k) + margin;
    if (d(k) == 0) {
      if (o(k) < lo || o(k) > hi) return false;
      continue;
    }
    double a = (lo - o(k)) / d(k), b = (hi - o(k)) / d(k);
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
    if (t0 > t1) return false;
  }
  return true;
}

// Nodes of the tree over n triangles. build() splits a range at its middle down to kLeafSize,
// so the tree's shape depends on n alone and each subtree takes one contiguous block of nodes
// in preorder: its two halves can be built at the same time, each into its own block.
int tree_size(int n) { return n <= kLeafSize ? 1 : 1 + tree_size(n / 2) + tree_size(n - n / 2); }

}  // namespace

MeshQuery::MeshQuery(const TriMesh& mesh) {
  const Eigen::Index nf = mesh.F.rows(), nv = mesh.V.rows();
  if (nf == 0) throw std::invalid_argument("MeshQuery: the mesh has no triangle");
  for (Eigen::Index f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      if (mesh.F(f, k) < 0 || mesh.F(f, k) >= nv) {
        throw std::invalid_argument("MeshQuery: face " + std::to_string(f) + " has vertex index " +
                                    std::to_string(mesh.F(f, k)) + " outside [0, " +
                                    std::to_string(nv) + ")");
      }
    }
  }

  corner_vertex_.assign(mesh.F.data(), mesh.F.data() + mesh.F.size());  // row-major: 3 f + k

  // Per face, in parallel: corners, centroid and unit normal, and the box of the corners of each
  // run of faces.
  tri_.resize(nf);
  face_normal_.resize(nf);
  Array<BuildItem> items(nf);
  std::mutex mutex;
  std::vector<std::pair<int64_t, Eigen::AlignedBox3d>> run_boxes;  // (first face, box)
  math::parallel_for(
      nf,
      [&](int64_t b, int64_t e) {
        Eigen::AlignedBox3d box;
        for (int64_t f = b; f < e; ++f) {
          Triangle& t = tri_[f];
          t.a = mesh.V.row(mesh.F(f, 0)).cast<double>().transpose();
          t.b = mesh.V.row(mesh.F(f, 1)).cast<double>().transpose();
          t.c = mesh.V.row(mesh.F(f, 2)).cast<double>().transpose();
          items[f] = {(t.a + t.b + t.c) / 3.0, static_cast<int>(f)};
          const Vec3 n = (t.b - t.a).cross(t.c - t.a);
          const double len = n.norm();
          face_normal_[f] = len > 0 ? Vec3(n / len) : Vec3::Zero();
          box.extend(t.a).extend(t.b).extend(t.c);
        }
        std::lock_guard<std::mutex> lock(mutex);
        run_boxes.emplace_back(b, box);
      },
      kMinBuildChunk);
  for (const Triangle& t : tri_) volume_ += t.a.dot(t.b.cross(t.c)) / 6.0;

  // Edge h = 3 f + k runs from corner k of face f to corner k + 1. Sorted by their start vertex
  // (a counting sort, stable), the edges leaving u, which are also u's corners, sit together in
  // face order, each with its end vertex.
  const auto tail = [this](int64_t h) { return corner_vertex_[h]; };
  const auto head = [this](int64_t h) { return corner_vertex_[h - h % 3 + (h % 3 + 1) % 3]; };
  Array<int32_t> first_out(nv + 1, 0);  // edges leaving u: slots first_out[u] .. first_out[u + 1]
  for (int64_t h = 0; h < 3 * nf; ++h) ++first_out[tail(h) + 1];
  std::partial_sum(first_out.begin(), first_out.end(), first_out.begin());
  Array<int32_t> out_edge(3 * nf), out_head(3 * nf);  // per slot: h, and the vertex it ends at
  {
    Array<int32_t> next(first_out.begin(), first_out.end() - 1);
    for (int64_t h = 0; h < 3 * nf; ++h) {
      const int32_t slot = next[tail(h)]++;
      out_edge[slot] = static_cast<int32_t>(h);
      out_head[slot] = head(h);
    }
  }

  // Per vertex u, in parallel: its angle-weighted normal, summed over its corners in face order
  // (the order of a sum over the faces, whatever the thread count), and the twins of the edges
  // leaving it, for the edge pseudo-normals and the closedness test.
  vertex_normal_.resize(nv);
  twin_face_.resize(3 * nf);
  std::atomic<bool> closed{true};
  math::parallel_for(
      nv,
      [&](int64_t b, int64_t e) {
        bool all_paired = true;
        for (int64_t u = b; u < e; ++u) {
          Vec3 normal = Vec3::Zero();
          for (int32_t i = first_out[u]; i < first_out[u + 1]; ++i) {
            const int32_t h = out_edge[i], v = out_head[i];
            const Triangle& t = tri_[h / 3];
            const double angle = h % 3 == 0   ? corner_angle(t.a, t.b, t.c)
                                 : h % 3 == 1 ? corner_angle(t.b, t.c, t.a)
                                              : corner_angle(t.c, t.a, t.b);
            normal += angle * face_normal_[h / 3];
            int same = 0, twins = 0, twin = -1;
            for (int32_t j = first_out[u]; j < first_out[u + 1]; ++j) same += out_head[j] == v;
            for (int32_t j = first_out[v]; j < first_out[v + 1]; ++j) {
              if (out_head[j] == u) ++twins, twin = out_edge[j] / 3;
            }
            // An edge that repeats, or whose twin is missing or repeats, is not shared by
            // exactly two faces: the mesh is open there and the edge takes its face's normal.
            const bool paired = same == 1 && twins == 1;
            twin_face_[h] = paired ? twin : -1;
            all_paired = all_paired && paired;
          }
          vertex_normal_[u] = normal;
        }
        if (!all_paired) closed = false;
      },
      kMinBuildChunk);
  closed_ = closed;

  nodes_.resize(tree_size(static_cast<int>(nf)));
  // Up to num_threads() subtrees are built at the same time.
  int parallel_depth = 0;
  while ((2 << parallel_depth) <= math::num_threads()) ++parallel_depth;
  build(0, 0, static_cast<int>(nf), items.data(), parallel_depth);
  order_.resize(nf);
  for (Eigen::Index i = 0; i < nf; ++i) order_[i] = items[i].face;
  // build() merges the children's boxes: min and max are exact, so a node gets the box of its
  // corners, up to the sign of a zero bound, which no distance or ray test can tell. The root's
  // is public (bounds()): it is the box of the corners taken in face order, to the last bit
  // (merging the runs' boxes in order keeps the first of equal bounds, as one pass would).
  std::sort(run_boxes.begin(), run_boxes.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  Eigen::AlignedBox3d& root = nodes_.front().box;
  root.setEmpty();
  for (const auto& run : run_boxes) root.extend(run.second);
}

int MeshQuery::build(int id, int begin, int end, BuildItem* items, int parallel_depth) {
  Node& node = nodes_[id];
  node.begin = begin;
  node.end = end;
  if (end - begin <= kLeafSize) {
    for (int i = begin; i < end; ++i) {
      const Triangle& t = tri_[items[i].face];
      node.box.extend(t.a).extend(t.b).extend(t.c);
    }
    return id + 1;
  }
  Eigen::AlignedBox3d cbox;
  for (int i = begin; i < end; ++i) cbox.extend(items[i].centroid);
  // Median split on the longest axis of the centroids' box. The items carry their centroids,
  // so the partition reads them in order, not scattered over the mesh.
  int axis;
  cbox.sizes().maxCoeff(&axis);
  const int mid = (begin + end) / 2;
  std::nth_element(items + begin, items + mid, items + end,
                   [axis](const BuildItem& x, const BuildItem& y) {
                     return x.centroid[axis] < y.centroid[axis];
                   });
  node.left = id + 1;
  int next = 0;
  if (parallel_depth <= 0 || end - begin < 2 * kMinBuildChunk) {
    node.right = build(node.left, begin, mid, items, 0);
    next = build(node.right, mid, end, items, 0);
  } else {
    node.right = id + 1 + tree_size(mid - begin);
    math::parallel_for(2, [&](int64_t b, int64_t e) {
      for (int64_t child = b; child < e; ++child) {
        if (child == 0) {
          [[maybe_unused]] const int after_left =
              build(node.left, begin, mid, items, parallel_depth - 1);
          assert(after_left == node.right);
        } else {
          next = build(node.right, mid, end, items, parallel_depth - 1);
        }
      }
    });
  }
  node.box = nodes_[node.left].box.merged(nodes_[node.right].box);
  return next;
}

void MeshQuery::query(int id, const Vec3& p, Hit* best) const {
  const Node& n = nodes_[id];
  if (n.left < 0) {
    for (int i = n.begin; i < n.end; ++i) {
      const int f = order_[i];
      const Triangle& t = tri_[f];
      Vec3 q, bary;
      Feature feature;
      closest_on_triangle(p, t.a, t.b, t.c, &q, &bary, &feature);
      const double d = (p - q).squaredNorm();
      if (d < best->sqdist) *best = Hit{d, f, feature, q, bary};
    }
    return;
  }
  // Visit the nearer child first so that the farther one is usually pruned.
  const double dl = nodes_[n.left].box.squaredExteriorDistance(p);
  const double dr = nodes_[n.right].box.squaredExteriorDistance(p);
  const bool left_first = dl <= dr;
  const int first = left_first ? n.left : n.right, second = left_first ? n.right : n.left;
  if (std::min(dl, dr) < best->sqdist) query(first, p, best);
  if (std::max(dl, dr) < best->sqdist) query(second, p, best);
}

void MeshQuery::ray_query(int id, const Vec3& o, const Vec3& d, double* best) const {
  // 1 um, far above the rounding of a hit that Moller-Trumbore accepts: no hit is culled.
  constexpr double kMargin = 1e-6;
  const Node& n = nodes_[id];
  if (!ray_meets_box(o, d, n.box, kMargin)) return;
  if (n.left >= 0) {
    ray_query(n.left, o, d, best);
    ray_query(n.right, o, d, best);
    return;
  }
  for (int i = n.begin; i < n.end; ++i) {
    const Triangle& t = tri_[order_[i]];
    const double s = ray_triangle(o, d, t.a, t.b, t.c);
    if (s >= 0 && (*best < 0 || s < *best)) *best = s;
  }
}

double MeshQuery::ray_hit(const Vec3& o, const Vec3& d) const {
  double best = -1;
  ray_query(0, o, d, &best);
  return best;
}

MeshQuery::Hit MeshQuery::closest(const Vec3& p) const {
  Hit best{std::numeric_limits<double>::infinity(), 0, Feature::kV0, Vec3::Zero(), Vec3::Zero()};
  query(0, p, &best);
  return best;
}

Eigen::Vector3d MeshQuery::pseudo_normal(const Hit& hit) const {
  const int f = hit.face;
  switch (hit.feature) {
    case Feature::kV0: return vertex_normal_[corner_vertex_[3 * f + 0]];
    case Feature::kV1: return vertex_normal_[corner_vertex_[3 * f + 1]];
    case Feature::kV2: return vertex_normal_[corner_vertex_[3 * f + 2]];
    case Feature::kE01: return edge_normal(f, 0);
    case Feature::kE12: return edge_normal(f, 1);
    case Feature::kE20: return edge_normal(f, 2);
    case Feature::kFace: break;
  }
  return face_normal_[f];
}

Eigen::Vector3d MeshQuery::edge_normal(int f, int k) const {
  const int twin = twin_face_[3 * f + k];
  return twin < 0 ? face_normal_[f] : Vec3(face_normal_[f] + face_normal_[twin]);
}

double MeshQuery::distance(const Vec3& p, Vec3* closest_point, int* face) const {
  const Hit hit = closest(p);
  if (closest_point) *closest_point = hit.point;
  if (face) *face = hit.face;
  return std::sqrt(hit.sqdist);
}

double MeshQuery::signed_distance(const Vec3& p) const {
  const Hit hit = closest(p);
  const double d = std::sqrt(hit.sqdist);
  // On the surface itself the sign is irrelevant; elsewhere it is the side of the feature.
  return (p - hit.point).dot(pseudo_normal(hit)) < 0 ? -d : d;
}

ClosestPoints MeshQuery::closest_points(const Eigen::Ref<const RowMatrixX3f>& P) const {
  const Eigen::Index n = P.rows();
  ClosestPoints out;
  out.points.resize(n, 3);
  out.distances.resize(n);
  out.faces.resize(n);
  out.barycentric.resize(n, 3);
  math::parallel_for(
      n,
      [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) {
          const Hit hit = closest(P.row(i).cast<double>().transpose());
          out.points.row(i) = hit.point.cast<float>().transpose();
          out.distances[i] = static_cast<float>(std::sqrt(hit.sqdist));
          out.faces[i] = hit.face;
          out.barycentric.row(i) = hit.bary.cast<float>().transpose();
        }
      },
      kMinChunk);
  return out;
}

Eigen::VectorXf MeshQuery::distances(const Eigen::Ref<const RowMatrixX3f>& P) const {
  Eigen::VectorXf out(P.rows());
  math::parallel_for(
      P.rows(),
      [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) {
          out[i] = static_cast<float>(distance(P.row(i).cast<double>().transpose()));
        }
      },
      kMinChunk);
  return out;
}

Eigen::VectorXf MeshQuery::signed_distances(const Eigen::Ref<const RowMatrixX3f>& P) const {
  Eigen::VectorXf out(P.rows());
  math::parallel_for(
      P.rows(),
      [&](int64_t b, int64_t e) {
        for (int64_t i = b; i < e; ++i) {
          out[i] = static_cast<float>(signed_distance(P.row(i).cast<double>().transpose()));
        }
      },
      kMinChunk);
  return out;
}

}  // namespace imos::io
