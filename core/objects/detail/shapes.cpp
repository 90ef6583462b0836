#include "objects/detail/shapes.h"

#include <algorithm>
#include <string>
#include <cmath>
#include <map>
#include <numeric>
#include <stdexcept>
#include <tuple>
#include <unordered_map>

namespace imos::objects::detail {
namespace {

using io::TriMesh;

// Growable vertex and face lists, turned into a TriMesh at the end.
struct Builder {
  std::vector<Vec3> v;
  std::vector<Eigen::Vector3i> f;
  int add(const Vec3& p) {
    v.push_back(p);
    return static_cast<int>(v.size()) - 1;
  }
  void tri(int a, int b, int c) { f.emplace_back(a, b, c); }
  TriMesh mesh() const {
    TriMesh m;
    m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
    for (size_t i = 0; i < v.size(); ++i) m.V.row(i) = v[i].cast<float>().transpose();
    m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
    for (size_t i = 0; i < f.size(); ++i) m.F.row(i) = f[i].transpose();
    return m;
  }
};

Vec3 vertex(const TriMesh& m, int i) { return m.V.row(i).cast<double>().transpose(); }

// Orients every face of a star-shaped mesh (boxes, pyramids, spheres) away from `centre`.
TriMesh orient_away_from(TriMesh m, const Vec3& centre) {
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Vec3 a = vertex(m, m.F(f, 0)), b = vertex(m, m.F(f, 1)), c = vertex(m, m.F(f, 2));
    if ((b - a).cross(c - a).dot((a + b + c) / 3 - centre) < 0) std::swap(m.F(f, 1), m.F(f, 2));
  }
  return m;
}

uint64_t edge_key(int32_t u, int32_t v) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(u)) << 32) | static_cast<uint32_t>(v);
}

}  // namespace

TriMesh box_mesh(const Vec3& size, int n) {
  Builder b;
  const Vec3 h = size / 2;
  for (int a = 0; a < 3; ++a) {
    for (int s = -1; s <= 1; s += 2) {
      const int u = (a + 1) % 3, w = (a + 2) % 3;
      const int base = static_cast<int>(b.v.size());
      for (int j = 0; j <= n; ++j) {
        for (int i = 0; i <= n; ++i) {
          Vec3 p;
          p[a] = s * h[a];
          p[u] = (-1 + 2.0 * i / n) * h[u];
          p[w] = (-1 + 2.0 * j / n) * h[w];
          b.add(p);
        }
      }
      for (int j = 0; j < n; ++j) {
        for (int i = 0; i < n; ++i) {
          const int p00 = base + j * (n + 1) + i, p10 = p00 + 1, p01 = p00 + n + 1, p11 = p01 + 1;
          b.tri(p00, p10, p11);
          b.tri(p00, p11, p01);
        }
      }
    }
  }
  return orient_away_from(weld(b.mesh(), 1e-9), Vec3::Zero());
}

TriMesh icosphere_mesh(double r, int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vec3> v = {{-1, t, 0}, {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                         {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> g;
    for (const auto& t3 : f) {
      const int a = midpoint(t3[0], t3[1]), b = midpoint(t3[1], t3[2]), c = midpoint(t3[2], t3[0]);
      g.emplace_back(t3[0], a, c);
      g.emplace_back(t3[1], b, a);
      g.emplace_back(t3[2], c, b);
      g.emplace_back(a, b, c);
    }
    f.swap(g);
  }
  Builder b;
  for (const auto& p : v) b.add(r * p);
  b.f = f;
  return orient_away_from(b.mesh(), Vec3::Zero());
}

TriMesh pyramid_mesh(double base, double height, int n) {
  Builder b;
  const double h = base / 2;
  const Vec3 apex(0, height, 0);
  const Vec3 corners[4] = {{-h, 0, -h}, {h, 0, -h}, {h, 0, h}, {-h, 0, h}};
  // Base: an n by n grid.
  {
    const int start = static_cast<int>(b.v.size());
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) b.add(Vec3(-h + base * i / n, 0, -h + base * j / n));
    }
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const int p00 = start + j * (n + 1) + i, p10 = p00 + 1, p01 = p00 + n + 1, p11 = p01 + 1;
        b.tri(p00, p10, p11);
        b.tri(p00, p11, p01);
      }
    }
  }
  // Sides: triangles subdivided into n rows.
  for (int s = 0; s < 4; ++s) {
    const Vec3 A = corners[s], B = corners[(s + 1) % 4];
    std::map<std::pair<int, int>, int> id;
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; i + j <= n; ++j) {
        id[{i, j}] = b.add(A + (B - A) * i / n + (apex - A) * j / n);
      }
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; i + j < n; ++j) {
        b.tri(id[{i, j}], id[{i + 1, j}], id[{i, j + 1}]);
        if (i + j + 2 <= n) b.tri(id[{i + 1, j}], id[{i + 1, j + 1}], id[{i, j + 1}]);
      }
    }
  }
  // The centroid of a square pyramid is at a quarter of its height.
  return orient_away_from(weld(b.mesh(), 1e-9), Vec3(0, height / 4, 0));
}

TriMesh torus_mesh(double R, double r, int segments, int tube_segments) {
  Builder b;
  for (int i = 0; i < segments; ++i) {
    const double u = 2 * M_PI * i / segments;
    for (int j = 0; j < tube_segments; ++j) {
      const double w = 2 * M_PI * j / tube_segments;
      const double rad = R + r * std::cos(w);
      b.add(Vec3(rad * std::cos(u), r * std::sin(w), -rad * std::sin(u)));
    }
  }
  for (int i = 0; i < segments; ++i) {
    for (int j = 0; j < tube_segments; ++j) {
      const int i1 = (i + 1) % segments, j1 = (j + 1) % tube_segments;
      const int a = i * tube_segments + j, bb = i1 * tube_segments + j;
      const int c = i1 * tube_segments + j1, d = i * tube_segments + j1;
      b.tri(a, bb, c);
      b.tri(a, c, d);
    }
  }
  TriMesh m = b.mesh();
  return signed_volume(m) < 0 ? flipped(m) : m;
}

TriMesh lathe_mesh(const std::vector<Vec2>& profile, int segments) {
  if (profile.size() < 3 || profile.front().x() != 0 || profile.back().x() != 0) {
    throw std::invalid_argument("lathe_mesh: the profile must start and end on the axis");
  }
  Builder b;
  const int bottom = b.add(Vec3(0, profile.front().y(), 0));
  std::vector<int> ring_start;
  for (size_t k = 1; k + 1 < profile.size(); ++k) {
    const double r = profile[k].x(), y = profile[k].y();
    if (!(r > 0)) throw std::invalid_argument("lathe_mesh: inner profile points need radius > 0");
    ring_start.push_back(static_cast<int>(b.v.size()));
    for (int j = 0; j < segments; ++j) {
      const double t = 2 * M_PI * j / segments;
      b.add(Vec3(r * std::cos(t), y, -r * std::sin(t)));
    }
  }
  const int top = b.add(Vec3(0, profile.back().y(), 0));
  const int rings = static_cast<int>(ring_start.size());
  for (int j = 0; j < segments; ++j) {
    const int j1 = (j + 1) % segments;
    b.tri(bottom, ring_start[0] + j1, ring_start[0] + j);
    for (int k = 0; k + 1 < rings; ++k) {
      const int a = ring_start[k] + j, a1 = ring_start[k] + j1;
      const int c = ring_start[k + 1] + j, c1 = ring_start[k + 1] + j1;
      b.tri(a, a1, c1);
      b.tri(a, c1, c);
    }
    b.tri(top, ring_start[rings - 1] + j, ring_start[rings - 1] + j1);
  }
  TriMesh m = b.mesh();
  return signed_volume(m) < 0 ? flipped(m) : m;
}

std::vector<Vec2> densify(const std::vector<Vec2>& polyline, double max_len) {
  std::vector<Vec2> out;
  for (size_t i = 0; i + 1 < polyline.size(); ++i) {
    const Vec2 a = polyline[i], b = polyline[i + 1];
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / max_len)));
    for (int k = 0; k < n; ++k) out.push_back(a + (b - a) * (double(k) / n));
  }
  if (!polyline.empty()) out.push_back(polyline.back());
  return out;
}

std::vector<Vec2> arc(const Vec2& centre, double radius, double a0, double a1, int n) {
  std::vector<Vec2> out;
  for (int k = 0; k <= n; ++k) {
    const double a = a0 + (a1 - a0) * k / n;
    out.push_back(centre + radius * Vec2(std::cos(a), std::sin(a)));
  }
  return out;
}

TriMesh merge(const std::vector<TriMesh>& parts) {
  Eigen::Index nv = 0, nf = 0;
  for (const auto& p : parts) nv += p.V.rows(), nf += p.F.rows();
  TriMesh m;
  m.V.resize(nv, 3);
  m.F.resize(nf, 3);
  Eigen::Index ov = 0, of = 0;
  for (const auto& p : parts) {
    m.V.middleRows(ov, p.V.rows()) = p.V;
    m.F.middleRows(of, p.F.rows()) = p.F.array() + static_cast<int32_t>(ov);
    ov += p.V.rows();
    of += p.F.rows();
  }
  return m;
}

TriMesh weld(const TriMesh& mesh, double eps) {
  std::map<std::tuple<int64_t, int64_t, int64_t>, int> index;
  std::vector<int> remap(mesh.V.rows());
  Builder b;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    const Vec3 p = vertex(mesh, static_cast<int>(i));
    const auto key = std::make_tuple(std::llround(p.x() / eps), std::llround(p.y() / eps),
                                     std::llround(p.z() / eps));
    auto [it, fresh] = index.emplace(key, static_cast<int>(b.v.size()));
    if (fresh) b.add(p);
    remap[i] = it->second;
  }
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const int a = remap[mesh.F(f, 0)], c = remap[mesh.F(f, 1)], d = remap[mesh.F(f, 2)];
    if (a != c && c != d && a != d) b.tri(a, c, d);
  }
  // Drop vertices no face uses any more.
  std::vector<int> used(b.v.size(), -1);
  Builder out;
  for (auto& t : b.f) {
    for (int k = 0; k < 3; ++k) {
      if (used[t[k]] < 0) used[t[k]] = out.add(b.v[t[k]]);
      t[k] = used[t[k]];
    }
    out.f.push_back(t);
  }
  return out.mesh();
}

TriMesh transformed(const TriMesh& mesh, const Eigen::Affine3d& T) {
  TriMesh m = mesh;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    m.V.row(i) = (T * vertex(mesh, static_cast<int>(i))).cast<float>().transpose();
  }
  return T.linear().determinant() < 0 ? flipped(m) : m;
}

TriMesh fit_to_size(const TriMesh& mesh, const Vec3& size) {
  const Eigen::Vector3f lo = mesh.V.colwise().minCoeff(), hi = mesh.V.colwise().maxCoeff();
  const Vec3 extent = (hi - lo).cast<double>();
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  const Vec3 scale = size.cwiseQuotient(extent.cwiseMax(1e-12));
  T.linear() = scale.asDiagonal();
  const Vec3 bottom_centre((lo.x() + hi.x()) / 2.0, lo.y(), (lo.z() + hi.z()) / 2.0);
  T.translation() = -scale.cwiseProduct(bottom_centre);
  return transformed(mesh, T);
}

double signed_volume(const TriMesh& mesh) {
  double v = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    v += vertex(mesh, mesh.F(f, 0)).dot(vertex(mesh, mesh.F(f, 1)).cross(vertex(mesh, mesh.F(f, 2))));
  }
  return v / 6.0;
}

TriMesh flipped(const TriMesh& mesh) {
  TriMesh m = mesh;
  m.F.col(1).swap(m.F.col(2));
  return m;
}

std::vector<TriMesh> components(const TriMesh& mesh) {
  std::vector<int> parent(mesh.V.rows());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int k = 1; k < 3; ++k) parent[find(mesh.F(f, 0))] = find(mesh.F(f, k));
  }
  std::map<int, Builder> parts;
  std::map<int, std::unordered_map<int, int>> local;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const int root = find(mesh.F(f, 0));
    Builder& b = parts[root];
    auto& l = local[root];
    int idx[3];
    for (int k = 0; k < 3; ++k) {
      auto [it, fresh] = l.emplace(mesh.F(f, k), static_cast<int>(b.v.size()));
      if (fresh) b.add(vertex(mesh, mesh.F(f, k)));
      idx[k] = it->second;
    }
    b.tri(idx[0], idx[1], idx[2]);
  }
  std::vector<TriMesh> out;
  for (const auto& [root, b] : parts) out.push_back(b.mesh());
  return out;
}

TriMesh cap_holes(const TriMesh& mesh) {
  std::unordered_map<uint64_t, int> directed;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) directed[edge_key(mesh.F(f, k), mesh.F(f, (k + 1) % 3))]++;
  }
  // A boundary edge u->v has no twin v->u; the cap needs v->u, so walk the loops backwards.
  std::unordered_map<int, int> next;  // v -> u for every boundary edge u->v
  for (const auto& [key, count] : directed) {
    const int u = static_cast<int>(key >> 32), v = static_cast<int>(key & 0xffffffffu);
    if (!directed.count(edge_key(v, u))) next[v] = u;
  }
  Builder b;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) b.add(vertex(mesh, static_cast<int>(i)));
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) b.tri(mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2));
  std::unordered_map<int, bool> done;
  for (const auto& [start, unused] : next) {
    if (done[start]) continue;
    std::vector<int> loop;
    for (int v = start; !done[v] && next.count(v); v = next[v]) {
      done[v] = true;
      loop.push_back(v);
    }
    if (loop.size() < 3) continue;
    Vec3 c = Vec3::Zero();
    for (int v : loop) c += b.v[v];
    const int centre = b.add(c / static_cast<double>(loop.size()));
    for (size_t k = 0; k < loop.size(); ++k) b.tri(loop[k], loop[(k + 1) % loop.size()], centre);
  }
  return b.mesh();
}

TriMesh loop_subdivide(const TriMesh& mesh) {
  if (!is_closed(mesh)) throw std::invalid_argument("loop_subdivide: the mesh must be closed");
  const int nv = static_cast<int>(mesh.V.rows());
  // The vertex opposite each directed edge, and each vertex's neighbours.
  std::unordered_map<uint64_t, int> opposite;
  std::vector<std::vector<int>> ring(nv);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int u = mesh.F(f, k), v = mesh.F(f, (k + 1) % 3), w = mesh.F(f, (k + 2) % 3);
      opposite[edge_key(u, v)] = w;
      ring[u].push_back(v);  // each neighbour once: u -> v appears in exactly one face
    }
  }
  Builder b;
  for (int i = 0; i < nv; ++i) {
    const int n = static_cast<int>(ring[i].size());
    const double beta = n == 3 ? 3.0 / 16.0 : 3.0 / (8.0 * n);
    Vec3 sum = Vec3::Zero();
    for (int j : ring[i]) sum += vertex(mesh, j);
    b.add((1 - n * beta) * vertex(mesh, i) + beta * sum);
  }
  std::unordered_map<uint64_t, int> edge_vertex;
  auto midpoint = [&](int u, int v) {
    const uint64_t key = edge_key(std::min(u, v), std::max(u, v));
    auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return it->second;
    const Vec3 p = 0.375 * (vertex(mesh, u) + vertex(mesh, v)) +
                   0.125 * (vertex(mesh, opposite.at(edge_key(u, v))) +
                            vertex(mesh, opposite.at(edge_key(v, u))));
    const int id = b.add(p);
    edge_vertex.emplace(key, id);
    return id;
  };
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const int a = mesh.F(f, 0), c = mesh.F(f, 1), d = mesh.F(f, 2);
    const int ac = midpoint(a, c), cd = midpoint(c, d), da = midpoint(d, a);
    b.tri(a, ac, da);
    b.tri(c, cd, ac);
    b.tri(d, da, cd);
    b.tri(ac, cd, da);
  }
  return b.mesh();
}

bool is_closed(const TriMesh& mesh) {
  std::unordered_map<uint64_t, int> directed;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      if (++directed[edge_key(mesh.F(f, k), mesh.F(f, (k + 1) % 3))] > 1) return false;
    }
  }
  for (const auto& [key, count] : directed) {
    const int u = static_cast<int>(key >> 32), v = static_cast<int>(key & 0xffffffffu);
    if (!directed.count(edge_key(v, u))) return false;
  }
  return !directed.empty();
}

}  // namespace imos::objects::detail
