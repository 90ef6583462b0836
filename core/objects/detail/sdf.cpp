#include "objects/detail/sdf.h"

#include <algorithm>
#include <string>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <unordered_map>

#include "math/parallel_for.h"

namespace imos::objects::detail {
namespace {

Eigen::AlignedBox3d box_around(const Vec3& lo, const Vec3& hi) { return {lo, hi}; }

// Distance from p to the segment a-b.
double segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (p - (a + t * ab)).norm();
}

// Crossing-number point-in-polygon test for the closed polygon `poly`.
bool inside_polygon(const Vec2& p, const std::vector<Vec2>& poly) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2 &a = poly[i], &b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

// Exact signed distance to a closed polygon; `closed_edges` false leaves out the edge from the
// last point back to the first (the axis segment of a revolved profile, not a real surface).
double polygon_sdf(const Vec2& p, const std::vector<Vec2>& poly, bool closed_edges) {
  double d = std::numeric_limits<double>::infinity();
  const size_t n = poly.size();
  for (size_t i = 0; i + 1 < n; ++i) d = std::min(d, segment_distance(p, poly[i], poly[i + 1]));
  if (closed_edges) d = std::min(d, segment_distance(p, poly[n - 1], poly[0]));
  return inside_polygon(p, poly) ? -d : d;
}

Eigen::AlignedBox2d polygon_box(const std::vector<Vec2>& poly) {
  Eigen::AlignedBox2d b;
  for (const auto& p : poly) b.extend(p);
  return b;
}

}  // namespace

Sdf sphere(const Vec3& c, double r) {
  return {[c, r](const Vec3& p) { return (p - c).norm() - r; },
          box_around(c - Vec3::Constant(r), c + Vec3::Constant(r))};
}

Sdf ellipsoid(const Vec3& c, const Vec3& radii) {
  // Quilez's bound: k0 (k0 - 1) / k1, exact on the surface.
  return {[c, radii](const Vec3& p) {
            const Vec3 q = p - c;
            const double k0 = q.cwiseQuotient(radii).norm();
            const double k1 = q.cwiseQuotient(radii.cwiseProduct(radii)).norm();
            return k1 > 0 ? k0 * (k0 - 1.0) / k1 : -radii.minCoeff();
          },
          box_around(c - radii, c + radii)};
}

Sdf box(const Vec3& c, const Vec3& half, double round) {
  const Vec3 inner = (half - Vec3::Constant(round)).cwiseMax(0.0);
  return {[c, inner, round](const Vec3& p) {
            const Vec3 q = (p - c).cwiseAbs() - inner;
            return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0) - round;
          },
          box_around(c - half, c + half)};
}

Sdf capsule(const Vec3& a, const Vec3& b, double r) { return tapered_capsule(a, b, r, r); }

Sdf tapered_capsule(const Vec3& a, const Vec3& b, double ra, double rb) {
  Eigen::AlignedBox3d bx;
  bx.extend(a - Vec3::Constant(ra)).extend(a + Vec3::Constant(ra));
  bx.extend(b - Vec3::Constant(rb)).extend(b + Vec3::Constant(rb));
  return {[a, b, ra, rb](const Vec3& p) {
            const Vec3 ab = b - a;
            const double len2 = ab.squaredNorm();
            const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
            return (p - (a + t * ab)).norm() - (ra + t * (rb - ra));
          },
          bx};
}

Sdf cylinder(const Vec3& a, const Vec3& b, double r, double round) {
  const Vec3 axis = (b - a).normalized();
  const double half = (b - a).norm() / 2;
  const Vec3 c = (a + b) / 2;
  Eigen::AlignedBox3d bx;
  // Box of the two end discs.
  const Vec3 ext = r * (Vec3::Ones() - axis.cwiseProduct(axis)).cwiseMax(0.0).cwiseSqrt();
  bx.extend(a - ext).extend(a + ext).extend(b - ext).extend(b + ext);
  return {[c, axis, half, r, round](const Vec3& p) {
            const Vec3 q = p - c;
            const double y = q.dot(axis);
            const double rad = (q - y * axis).norm();
            const Vec2 d(rad - (r - round), std::abs(y) - (half - round));
            return std::min(std::max(d.x(), d.y()), 0.0) + d.cwiseMax(0.0).norm() - round;
          },
          bx};
}

Sdf torus(const Vec3& c, double R, double r) {
  return {[c, R, r](const Vec3& p) {
            const Vec3 q = p - c;
            const Vec2 t(std::hypot(q.x(), q.z()) - R, q.y());
            return t.norm() - r;
          },
          box_around(c - Vec3(R + r, r, R + r), c + Vec3(R + r, r, R + r))};
}

Sdf arc_tube(const Vec3& c, double R, double r, double a0, double a1) {
  Eigen::AlignedBox3d bx;
  for (int k = 0; k <= 64; ++k) {
    const double a = a0 + (a1 - a0) * k / 64;
    const Vec3 p = c + R * Vec3(std::cos(a), std::sin(a), 0);
    bx.extend(p - Vec3::Constant(r)).extend(p + Vec3::Constant(r));
  }
  return {[c, R, r, a0, a1](const Vec3& p) {
            const Vec3 q = p - c;
            double a = std::atan2(q.y(), q.x());
            // Bring the angle into [a0, a0 + 2 pi) before clamping to the arc.
            while (a < a0) a += 2 * M_PI;
            while (a >= a0 + 2 * M_PI) a -= 2 * M_PI;
            if (a > a1) {
              // Past the end: the nearer end point.
              const double mid = a1 + (a0 + 2 * M_PI - a1) / 2;
              a = a < mid ? a1 : a0;
            }
            const Vec3 on = c + R * Vec3(std::cos(a), std::sin(a), 0);
            return (p - on).norm() - r;
          },
          bx};
}

Sdf revolve(const std::vector<Vec2>& profile) {
  if (profile.size() < 3 || profile.front().x() != 0 || profile.back().x() != 0) {
    throw std::invalid_argument("revolve: the profile must start and end on the axis");
  }
  const Eigen::AlignedBox2d b2 = polygon_box(profile);
  const double R = b2.max().x();
  return {[profile](const Vec3& p) {
            return polygon_sdf(Vec2(std::hypot(p.x(), p.z()), p.y()), profile, false);
          },
          box_around(Vec3(-R, b2.min().y(), -R), Vec3(R, b2.max().y(), R))};
}

Sdf extrude(const std::vector<Vec2>& polygon, double half_depth, double round) {
  const Eigen::AlignedBox2d b2 = polygon_box(polygon);
  return {[polygon, half_depth, round](const Vec3& p) {
            const double d2 = polygon_sdf(Vec2(p.x(), p.y()), polygon, true) + round;
            const Vec2 w(d2, std::abs(p.z()) - (half_depth - round));
            return std::min(std::max(w.x(), w.y()), 0.0) + w.cwiseMax(0.0).norm() - round;
          },
          box_around(Vec3(b2.min().x(), b2.min().y(), -half_depth),
                     Vec3(b2.max().x(), b2.max().y(), half_depth))};
}

Sdf mesh_sdf(std::shared_ptr<const io::MeshQuery> query) {
  const Eigen::AlignedBox3d bx = query->bounds();
  return {[query](const Vec3& p) { return query->signed_distance(p); }, bx};
}

Sdf transform(const Sdf& s, const Eigen::Affine3d& T) {
  const Eigen::Affine3d inv = T.inverse();
  Eigen::AlignedBox3d bx;
  for (int k = 0; k < 8; ++k) {
    bx.extend(T * s.box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
  }
  // Rigid maps keep distances; the recipes use rotations and translations only.
  return {[f = s.f, inv](const Vec3& p) { return f(inv * p); }, bx};
}

Sdf unite(const std::vector<Sdf>& parts) {
  Eigen::AlignedBox3d bx;
  for (const auto& s : parts) bx.extend(s.box);
  return {[parts](const Vec3& p) {
            double d = std::numeric_limits<double>::infinity();
            for (const auto& s : parts) d = std::min(d, s.f(p));
            return d;
          },
          bx};
}

Sdf smooth_unite(const std::vector<Sdf>& parts, double k) {
  Eigen::AlignedBox3d bx;
  for (const auto& s : parts) bx.extend(s.box);
  bx.extend(bx.min() - Vec3::Constant(k)).extend(bx.max() + Vec3::Constant(k));
  return {[parts, k](const Vec3& p) {
            double d = std::numeric_limits<double>::infinity();
            for (const auto& s : parts) {
              const double b = s.f(p);
              if (!std::isfinite(d)) {
                d = b;
                continue;
              }
              // Quilez's polynomial smooth minimum.
              const double h = std::clamp(0.5 + 0.5 * (b - d) / k, 0.0, 1.0);
              d = b * (1 - h) + d * h - k * h * (1 - h);
            }
            return d;
          },
          bx};
}

Sdf subtract(const Sdf& a, const Sdf& b) {
  return {[fa = a.f, fb = b.f](const Vec3& p) { return std::max(fa(p), -fb(p)); }, a.box};
}

Sdf intersect(const Sdf& a, const Sdf& b) {
  Eigen::AlignedBox3d bx = a.box.intersection(b.box);
  return {[fa = a.f, fb = b.f](const Vec3& p) { return std::max(fa(p), fb(p)); }, bx};
}

Sdf offset(const Sdf& s, double r) {
  Eigen::AlignedBox3d bx = s.box;
  if (r > 0) bx.extend(bx.min() - Vec3::Constant(r)).extend(bx.max() + Vec3::Constant(r));
  return {[f = s.f, r](const Vec3& p) { return f(p) - r; }, bx};
}

Eigen::Affine3d rot_x(double deg) {
  return Eigen::Affine3d(Eigen::AngleAxisd(deg * M_PI / 180, Vec3::UnitX()));
}
Eigen::Affine3d rot_y(double deg) {
  return Eigen::Affine3d(Eigen::AngleAxisd(deg * M_PI / 180, Vec3::UnitY()));
}
Eigen::Affine3d rot_z(double deg) {
  return Eigen::Affine3d(Eigen::AngleAxisd(deg * M_PI / 180, Vec3::UnitZ()));
}
Eigen::Affine3d translate(const Vec3& t) { return Eigen::Affine3d(Eigen::Translation3d(t)); }

io::TriMesh contour(const Sdf& s, double h) { return contour(s, Vec3::Constant(h)); }

io::TriMesh contour(const Sdf& s, const Vec3& cell) {
  if (!(cell.minCoeff() > 0) || s.box.isEmpty()) {
    throw std::invalid_argument("contour: bad cell size or empty shape");
  }
  constexpr int kStride = 4;  // coarse grid step, in cells
  const Vec3 lo = s.box.min() - 2 * cell;
  const Vec3 extent = s.box.sizes() + 4 * cell;
  // Whole coarse cells, so that every fine point lies on or inside a coarse cell.
  Eigen::Vector3i n;
  for (int a = 0; a < 3; ++a) {
    n[a] = kStride * static_cast<int>(std::ceil(extent[a] / cell[a] / kStride)) + 1;
  }
  const int64_t nx = n.x(), ny = n.y(), nz = n.z();
  auto index = [&](int64_t i, int64_t j, int64_t k) { return (k * ny + j) * nx + i; };
  auto point = [&](int64_t i, int64_t j, int64_t k) {
    return Vec3(lo.x() + cell.x() * i, lo.y() + cell.y() * j, lo.z() + cell.z() * k);
  };

  // 1. Coarse grid.
  const int64_t cx = (nx - 1) / kStride + 1, cy = (ny - 1) / kStride + 1, cz = (nz - 1) / kStride + 1;
  std::vector<double> coarse(cx * cy * cz);
  math::parallel_for(cz, [&](int64_t kb, int64_t ke) {
    for (int64_t k = kb; k < ke; ++k)
      for (int64_t j = 0; j < cy; ++j)
        for (int64_t i = 0; i < cx; ++i)
          coarse[(k * cy + j) * cx + i] = s(point(i * kStride, j * kStride, k * kStride));
  });

  // 2. Fine grid: exact values inside coarse cells the surface may cross; elsewhere the sign of
  // the cell's corners (a 1-Lipschitz function cannot change sign within `reach` of a corner;
  // the factor 2 covers the approximate primitives).
  const double reach = 2.0 * kStride * cell.norm();
  std::vector<double> v(nx * ny * nz);
  std::vector<char> near((cx - 1) * (cy - 1) * (cz - 1), 0);
  for (int64_t k = 0; k + 1 < cz; ++k)
    for (int64_t j = 0; j + 1 < cy; ++j)
      for (int64_t i = 0; i + 1 < cx; ++i) {
        double m = std::numeric_limits<double>::infinity();
        for (int c = 0; c < 8; ++c) {
          const double d = coarse[((k + (c >> 2 & 1)) * cy + j + (c >> 1 & 1)) * cx + i + (c & 1)];
          m = std::min(m, std::abs(d));
        }
        near[(k * (cy - 1) + j) * (cx - 1) + i] = m < reach;
      }
  auto cell_near = [&](int64_t ci, int64_t cj, int64_t ck) {
    if (ci < 0 || cj < 0 || ck < 0 || ci + 1 >= cx || cj + 1 >= cy || ck + 1 >= cz) return false;
    return near[(ck * (cy - 1) + cj) * (cx - 1) + ci] != 0;
  };
  math::parallel_for(nz, [&](int64_t kb, int64_t ke) {
    for (int64_t k = kb; k < ke; ++k)
      for (int64_t j = 0; j < ny; ++j)
        for (int64_t i = 0; i < nx; ++i) {
          // A point on a coarse cell's face or edge belongs to up to 8 cells.
          const int64_t ci = i / kStride, cj = j / kStride, ck = k / kStride;
          const bool bi = i % kStride == 0, bj = j % kStride == 0, bk = k % kStride == 0;
          bool exact = false;
          for (int c = 0; c < 8 && !exact; ++c) {
            if (((c & 1) && !bi) || ((c & 2) && !bj) || ((c & 4) && !bk)) continue;
            exact = cell_near(ci - (c & 1), cj - (c >> 1 & 1), ck - (c >> 2 & 1));
          }
          v[index(i, j, k)] = exact ? s(point(i, j, k)) : coarse[(ck * cy + cj) * cx + ci];
        }
  });
  // No value may be exactly zero: the level set is then a manifold.
  for (double& x : v) {
    if (std::abs(x) < 1e-12) x = 1e-12;
  }

  // 3. Per cube, the surface polygons are the loops formed by one segment set per cube face.
  // A face's segments depend only on its own four values (ambiguous faces are resolved by the
  // asymptotic decider), so the two cubes sharing a face agree on them: the mesh is watertight
  // and every edge has exactly two faces. Segments run from the in->out crossing to the out->in
  // crossing walking the face counter-clockwise seen from outside the cube; the neighbour sees
  // the face mirrored, so each mesh edge is used once in each direction (consistent
  // orientation). Loops of 3 are triangles; longer loops are fans around a centre vertex
  // projected onto the surface (no fan diagonal can then coincide with another cube's edge).
  // Corners are numbered c = x + 2y + 4z.
  struct Face {
    int corner[4];
  };
  static const std::vector<Face> kFaces = [] {
    std::vector<Face> faces;
    for (int a = 0; a < 3; ++a) {
      const int u = (a + 1) % 3, w = (a + 2) % 3;
      for (int side = 0; side < 2; ++side) {
        Face f;
        const int ij[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};  // counter-clockwise about +a
        for (int k = 0; k < 4; ++k) {
          const int kk = side ? k : 3 - k;  // the -a face is seen from the other side
          f.corner[k] = (side << a) | (ij[kk][0] << u) | (ij[kk][1] << w);
        }
        faces.push_back(f);
      }
    }
    return faces;
  }();
  std::unordered_map<uint64_t, int> edge_vertex;
  std::vector<Vec3> verts;
  std::vector<Eigen::Vector3i> faces;
  const uint64_t n_points = static_cast<uint64_t>(nx * ny * nz);
  for (int64_t k = 0; k + 1 < nz; ++k) {
    for (int64_t j = 0; j + 1 < ny; ++j) {
      for (int64_t i = 0; i + 1 < nx; ++i) {
        int64_t id[8];
        double val[8];
        bool any_in = false, any_out = false;
        for (int c = 0; c < 8; ++c) {
          id[c] = index(i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1));
          val[c] = v[id[c]];
          (val[c] < 0 ? any_in : any_out) = true;
        }
        if (!any_in || !any_out) continue;
        auto pos = [&](int c) { return point(i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1)); };
        // Vertex on the cube edge between corners p and q, shared with the neighbour cubes.
        auto edge_vert = [&](int p, int q) {
          const int64_t a = std::min(id[p], id[q]), b = std::max(id[p], id[q]);
          const uint64_t key = static_cast<uint64_t>(a) * n_points + static_cast<uint64_t>(b);
          auto [it, fresh] = edge_vertex.emplace(key, static_cast<int>(verts.size()));
          if (fresh) {
            // Kept off the grid points: no near-zero-area triangles.
            const double t = std::clamp(val[p] / (val[p] - val[q]), 0.02, 0.98);
            verts.push_back(pos(p) + t * (pos(q) - pos(p)));
          }
          return it->second;
        };
        // next[v] = the vertex a segment leads to from vertex v (at most 12 per cube).
        std::unordered_map<int, int> next;
        for (const Face& f : kFaces) {
          const int* q = f.corner;
          bool in[4];
          int crossings = 0;
          for (int e = 0; e < 4; ++e) in[e] = val[q[e]] < 0;
          for (int e = 0; e < 4; ++e) crossings += in[e] != in[(e + 1) % 4];
          if (crossings == 0) continue;
          // The crossing on face edge e (corners e, e+1).
          auto X = [&](int e) { return edge_vert(q[e], q[(e + 1) % 4]); };
          if (crossings == 2) {
            int from = -1, to = -1;
            for (int e = 0; e < 4; ++e) {
              if (in[e] && !in[(e + 1) % 4]) from = e;
              if (!in[e] && in[(e + 1) % 4]) to = e;
            }
            next[X(from)] = X(to);
            continue;
          }
          // Four crossings: the corners alternate. The bilinear interpolant's saddle decides
          // whether the inside corners connect across the face (then the segments cut off the
          // outside corners) or not (they cut off the inside corners).
          const double v0 = val[q[0]], v1 = val[q[1]], v2 = val[q[2]], v3 = val[q[3]];
          const double den = v0 + v2 - v1 - v3;
          const double saddle = den != 0 ? (v0 * v2 - v1 * v3) / den : (v0 + v1 + v2 + v3) / 4;
          const bool inside_connected = saddle < 0;
          for (int c = 0; c < 4; ++c) {
            if (in[c] == inside_connected) continue;  // only cut off the other kind
            const int before = (c + 3) % 4, after = c;  // face edges (c-1, c) and (c, c+1)
            // From the in->out crossing to the out->in crossing.
            if (in[c]) {
              next[X(after)] = X(before);
            } else {
              next[X(before)] = X(after);
            }
          }
        }
        // Walk the loops.
        std::unordered_map<int, bool> used;
        for (const auto& [start, unused] : next) {
          if (used[start]) continue;
          std::vector<int> loop;
          for (int x = start; !used[x]; x = next.at(x)) {
            used[x] = true;
            loop.push_back(x);
          }
          if (loop.size() == 3) {
            faces.emplace_back(loop[0], loop[1], loop[2]);
            continue;
          }
          Vec3 c = Vec3::Zero();
          for (int x : loop) c += verts[x];
          c /= static_cast<double>(loop.size());
          // One Newton step onto the surface, kept inside the cube.
          const double e = 0.05 * cell.minCoeff();
          const Vec3 g((s(c + Vec3(e, 0, 0)) - s(c - Vec3(e, 0, 0))) / (2 * e),
                       (s(c + Vec3(0, e, 0)) - s(c - Vec3(0, e, 0))) / (2 * e),
                       (s(c + Vec3(0, 0, e)) - s(c - Vec3(0, 0, e))) / (2 * e));
          if (g.squaredNorm() > 1e-12) {
            const Vec3 moved = c - s(c) * g / g.squaredNorm();
            const Vec3 lo_c = pos(0), hi_c = pos(7);
            c = moved.cwiseMax(lo_c).cwiseMin(hi_c);
          }
          const int centre = static_cast<int>(verts.size());
          verts.push_back(c);
          for (size_t t = 0; t < loop.size(); ++t) {
            faces.emplace_back(centre, loop[t], loop[(t + 1) % loop.size()]);
          }
        }
      }
    }
  }
  io::TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (size_t i = 0; i < verts.size(); ++i) m.V.row(i) = verts[i].cast<float>().transpose();
  m.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) m.F.row(i) = faces[i].transpose();
  // The rule above fixes one orientation for every face; make it the outward one.
  double volume = 0;
  for (const auto& f : faces) volume += verts[f[0]].dot(verts[f[1]].cross(verts[f[2]]));
  if (volume < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

}  // namespace imos::objects::detail
