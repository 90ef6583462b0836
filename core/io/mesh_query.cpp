#include "io/mesh_query.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "math/parallel_for.h"

namespace imos::io {
namespace {

using Vec3 = Eigen::Vector3d;
constexpr int kLeafSize = 4;
// Below this many query points the batched forms run on the calling thread.
constexpr int64_t kMinChunk = 256;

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

uint64_t edge_key(int32_t u, int32_t v) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(u)) << 32) | static_cast<uint32_t>(v);
}

}  // namespace

MeshQuery::MeshQuery(const TriMesh& mesh) : F_(mesh.F) {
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
  tri_.resize(nf);
  face_normal_.resize(nf);
  vertex_normal_.assign(nv, Vec3::Zero());
  std::vector<Vec3> centroid(nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    Triangle& t = tri_[f];
    t.a = mesh.V.row(mesh.F(f, 0)).cast<double>().transpose();
    t.b = mesh.V.row(mesh.F(f, 1)).cast<double>().transpose();
    t.c = mesh.V.row(mesh.F(f, 2)).cast<double>().transpose();
    centroid[f] = (t.a + t.b + t.c) / 3.0;
    const Vec3 n = (t.b - t.a).cross(t.c - t.a);
    volume_ += t.a.dot(t.b.cross(t.c)) / 6.0;
    const double len = n.norm();
    face_normal_[f] = len > 0 ? Vec3(n / len) : Vec3::Zero();
    vertex_normal_[mesh.F(f, 0)] += corner_angle(t.a, t.b, t.c) * face_normal_[f];
    vertex_normal_[mesh.F(f, 1)] += corner_angle(t.b, t.c, t.a) * face_normal_[f];
    vertex_normal_[mesh.F(f, 2)] += corner_angle(t.c, t.a, t.b) * face_normal_[f];
  }

  // Edge pseudo-normals and the closedness test from the directed edges.
  std::unordered_map<uint64_t, int> directed;  // (u, v) -> face, or -1 when it repeats
  directed.reserve(3 * nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      auto [it, fresh] = directed.emplace(edge_key(F_(f, k), F_(f, (k + 1) % 3)), int(f));
      if (!fresh) it->second = -1;
    }
  }
  closed_ = true;
  edge_normal_.resize(3 * nf);
  for (Eigen::Index f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t u = F_(f, k), v = F_(f, (k + 1) % 3);
      const auto self = directed.find(edge_key(u, v));
      const auto twin = directed.find(edge_key(v, u));
      if (self->second < 0 || twin == directed.end() || twin->second < 0) {
        closed_ = false;
        edge_normal_[3 * f + k] = face_normal_[f];
      } else {
        edge_normal_[3 * f + k] = face_normal_[f] + face_normal_[twin->second];
      }
    }
  }

  order_.resize(nf);
  std::iota(order_.begin(), order_.end(), 0);
  nodes_.reserve(2 * nf / kLeafSize + 2);
  build(0, static_cast<int>(nf), centroid);
}

int MeshQuery::build(int begin, int end, const std::vector<Vec3>& centroid) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Eigen::AlignedBox3d box, cbox;
  for (int i = begin; i < end; ++i) {
    const Triangle& t = tri_[order_[i]];
    box.extend(t.a).extend(t.b).extend(t.c);
    cbox.extend(centroid[order_[i]]);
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
                   [&](int x, int y) { return centroid[x][axis] < centroid[y][axis]; });
  const int l = build(begin, mid, centroid);
  const int r = build(mid, end, centroid);
  nodes_[id].left = l;
  nodes_[id].right = r;
  return id;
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
    case Feature::kV0: return vertex_normal_[F_(f, 0)];
    case Feature::kV1: return vertex_normal_[F_(f, 1)];
    case Feature::kV2: return vertex_normal_[F_(f, 2)];
    case Feature::kE01: return edge_normal_[3 * f + 0];
    case Feature::kE12: return edge_normal_[3 * f + 1];
    case Feature::kE20: return edge_normal_[3 * f + 2];
    case Feature::kFace: break;
  }
  return face_normal_[f];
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
