// Tests for io/mesh_query.h: closest points and signed distances against analytic shapes (a
// sphere, a cube), against brute force over a random triangle soup and damaged meshes, and
// golden hashes of every answer, so that a faster build cannot change a single bit.
#include "io/mesh_query.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <utility>
#include <vector>

namespace imos::io {
namespace {

// Latitude-longitude sphere of radius r: closed, counter-clockwise seen from outside.
TriMesh uv_sphere(double r, int stacks, int slices) {
  TriMesh m;
  m.V.resize(2 + (stacks - 1) * slices, 3);
  m.V.row(0) << 0, static_cast<float>(-r), 0;
  for (int i = 1; i < stacks; ++i) {
    const double phi = -M_PI / 2 + M_PI * i / stacks;
    for (int j = 0; j < slices; ++j) {
      const double th = 2 * M_PI * j / slices;
      m.V.row(1 + (i - 1) * slices + j) << static_cast<float>(r * std::cos(phi) * std::cos(th)),
          static_cast<float>(r * std::sin(phi)), static_cast<float>(-r * std::cos(phi) * std::sin(th));
    }
  }
  const int top = 1 + (stacks - 1) * slices;
  m.V.row(top) << 0, static_cast<float>(r), 0;
  std::vector<Eigen::Vector3i> f;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * slices + (j % slices); };
  for (int j = 0; j < slices; ++j) {
    f.emplace_back(0, ring(1, j + 1), ring(1, j));
    for (int i = 1; i + 1 < stacks; ++i) {
      f.emplace_back(ring(i, j), ring(i, j + 1), ring(i + 1, j + 1));
      f.emplace_back(ring(i, j), ring(i + 1, j + 1), ring(i + 1, j));
    }
    f.emplace_back(top, ring(stacks - 1, j), ring(stacks - 1, j + 1));
  }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.F.row(i) = f[i].transpose();
  return m;
}

// The unit cube [0,1]^3 as 12 outward triangles.
TriMesh unit_cube() {
  TriMesh m;
  m.V.resize(8, 3);
  for (int c = 0; c < 8; ++c) m.V.row(c) << float(c & 1), float(c >> 1 & 1), float(c >> 2 & 1);
  m.F.resize(12, 3);
  m.F << 0, 2, 3, 0, 3, 1,  // z = 0 (normal -z)
      4, 5, 7, 4, 7, 6,     // z = 1
      0, 1, 5, 0, 5, 4,     // y = 0
      2, 6, 7, 2, 7, 3,     // y = 1
      0, 4, 6, 0, 6, 2,     // x = 0
      1, 3, 7, 1, 7, 5;     // x = 1
  return m;
}

double box_sdf(const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = (p - Eigen::Vector3d::Constant(0.5)).cwiseAbs() - Eigen::Vector3d::Constant(0.5);
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

TEST(MeshQuery, CubeIsClosedWithUnitVolume) {
  const MeshQuery q(unit_cube());
  EXPECT_TRUE(q.closed());
  EXPECT_NEAR(q.volume(), 1.0, 1e-9);
  EXPECT_EQ(q.num_faces(), 12);
}

TEST(MeshQuery, OpenOrMisorientedMeshIsNotClosed) {
  TriMesh open = unit_cube();
  open.F.conservativeResize(11, 3);
  EXPECT_FALSE(MeshQuery(open).closed());
  TriMesh flipped_face = unit_cube();
  std::swap(flipped_face.F(0, 1), flipped_face.F(0, 2));
  EXPECT_FALSE(MeshQuery(flipped_face).closed());
}

// Signed distance to a cube is exact (planar faces), including near edges and corners, where
// the edge and vertex pseudo-normals decide the sign.
TEST(MeshQuery, CubeSignedDistanceMatchesAnalytic) {
  const MeshQuery q(unit_cube());
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-0.7, 1.7);
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    ASSERT_NEAR(q.signed_distance(p), box_sdf(p), 1e-6) << p.transpose();
  }
  // Points just outside an edge and a corner, and just inside them.
  EXPECT_GT(q.signed_distance(Eigen::Vector3d(1.001, 1.001, 0.5)), 0);
  EXPECT_GT(q.signed_distance(Eigen::Vector3d(-0.001, -0.001, -0.001)), 0);
  EXPECT_LT(q.signed_distance(Eigen::Vector3d(0.999, 0.999, 0.5)), 0);
  EXPECT_LT(q.signed_distance(Eigen::Vector3d(0.001, 0.001, 0.001)), 0);
}

// Against a sphere the mesh distance differs from |p| - r by at most the chord sagitta.
TEST(MeshQuery, SphereSignedDistanceMatchesAnalytic) {
  const double r = 0.05;
  const int stacks = 48, slices = 96;
  const TriMesh sphere = uv_sphere(r, stacks, slices);
  const MeshQuery q(sphere);
  ASSERT_TRUE(q.closed());
  EXPECT_NEAR(q.volume(), 4.0 / 3.0 * M_PI * r * r * r, 0.01 * r * r * r * 4);
  const double sagitta = r * (1 - std::cos(M_PI / stacks));  // the larger of the two chords
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-2 * r, 2 * r);
  RowMatrixX3f P(2000, 3);
  for (int i = 0; i < P.rows(); ++i) P.row(i) << float(u(rng)), float(u(rng)), float(u(rng));
  const Eigen::VectorXf sd = q.signed_distances(P);
  const ClosestPoints cp = q.closest_points(P);
  int inside = 0;
  for (int i = 0; i < P.rows(); ++i) {
    const Eigen::Vector3d p = P.row(i).cast<double>().transpose();
    const double exact = p.norm() - r;
    ASSERT_NEAR(sd[i], exact, sagitta + 1e-6) << p.transpose();
    if (std::abs(exact) > 2 * sagitta) {
      ASSERT_EQ(sd[i] < 0, exact < 0) << p.transpose();
    }
    inside += exact < 0;
    // The closest point is on the surface, at the reported distance.
    const Eigen::Vector3d c = cp.points.row(i).cast<double>().transpose();
    EXPECT_NEAR(c.norm(), r, sagitta + 1e-6);
    EXPECT_NEAR((p - c).norm(), cp.distances[i], 1e-6);
    EXPECT_NEAR(std::abs(sd[i]), cp.distances[i], 1e-6);
    // Barycentric coordinates reproduce it from the face's corners.
    const int f = cp.faces[i];
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      b += cp.barycentric(i, k) * sphere.V.row(sphere.F(f, k)).cast<double>().transpose();
    }
    EXPECT_NEAR((b - c).norm(), 0.0, 1e-6);
  }
  EXPECT_GT(inside, 100);  // the sample covers both sides
}

// nf separate triangles of size ~0.1 scattered over [-1,1]^3 (an open, unconnected mesh).
TriMesh triangle_soup(int nf, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1, 1);
  TriMesh soup;
  soup.V.resize(3 * nf, 3);
  soup.F.resize(nf, 3);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3f c(u(rng), u(rng), u(rng));
    for (int k = 0; k < 3; ++k) soup.V.row(3 * f + k) = (c + 0.1f * Eigen::Vector3f(u(rng), u(rng), u(rng))).transpose();
    soup.F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  }
  return soup;
}

// The brute-force reference: one MeshQuery per triangle of a soup.
std::vector<MeshQuery> one_query_per_triangle(const TriMesh& soup) {
  std::vector<MeshQuery> singles;
  for (int f = 0; f < soup.F.rows(); ++f) {
    TriMesh t;
    t.V = soup.V.middleRows(3 * f, 3);
    t.F.resize(1, 3);
    t.F << 0, 1, 2;
    singles.emplace_back(t);
  }
  return singles;
}

// The tree finds the same nearest distance as a brute-force scan.
TEST(MeshQuery, MatchesBruteForceOnTriangleSoup) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  const int nf = 500;
  const TriMesh soup = triangle_soup(nf, rng);
  const MeshQuery q(soup);
  EXPECT_FALSE(q.closed());
  // Brute force: the distance to each triangle by dense barycentric sampling is an upper bound;
  // a single-triangle MeshQuery gives the exact value.
  const std::vector<MeshQuery> singles = one_query_per_triangle(soup);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(1.5 * u(rng), 1.5 * u(rng), 1.5 * u(rng));
    double best = std::numeric_limits<double>::infinity();
    for (const auto& s : singles) best = std::min(best, s.distance(p));
    int face = -1;
    ASSERT_NEAR(q.distance(p, nullptr, &face), best, 1e-9);
    EXPECT_NEAR(singles[face].distance(p), best, 1e-9);
  }
}

TEST(MeshQuery, RayHitsTheCubeAndTheSphere) {
  const MeshQuery cube(unit_cube());
  EXPECT_DOUBLE_EQ(cube.ray_hit(Eigen::Vector3d(0.5, 0.25, -1), Eigen::Vector3d(0, 0, 1)), 1.0);
  EXPECT_DOUBLE_EQ(cube.ray_hit(Eigen::Vector3d(0.5, 0.25, -1), Eigen::Vector3d(0, 0, 2)), 0.5);  // units of |d|
  EXPECT_DOUBLE_EQ(cube.ray_hit(Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(1, 0, 0)), 0.5);  // from inside
  EXPECT_EQ(cube.ray_hit(Eigen::Vector3d(0.5, 0.5, -1), Eigen::Vector3d(0, 0, -1)), -1);         // pointing away
  EXPECT_EQ(cube.ray_hit(Eigen::Vector3d(2, 0.5, -1), Eigen::Vector3d(0, 0, 1)), -1);            // beside it
  const double r = 0.05;
  const MeshQuery sphere(uv_sphere(r, 48, 96));
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d d = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    EXPECT_NEAR(sphere.ray_hit(-d, d), 1 - r, r * (1 - std::cos(M_PI / 48)) * 2) << d.transpose();
  }
}

// The tree culls only triangles the ray cannot hit: the nearest hit is bit for bit the one of a
// test over every triangle, also for rays through the soup's corners and edges.
TEST(MeshQuery, RayHitMatchesEveryTriangleOnTriangleSoup) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> u(-1, 1);
  const int nf = 500;
  const TriMesh soup = triangle_soup(nf, rng);
  const MeshQuery q(soup);
  const std::vector<MeshQuery> singles = one_query_per_triangle(soup);
  int hits = 0;
  for (int i = 0; i < 600; ++i) {
    const Eigen::Vector3d o(2 * u(rng), 2 * u(rng), 2 * u(rng));
    // A third of the rays aim exactly at a corner, a third at an edge's midpoint.
    const int f = i % nf;
    const Eigen::Vector3d a = soup.V.row(3 * f).cast<double>().transpose(), b = soup.V.row(3 * f + 1).cast<double>().transpose();
    const Eigen::Vector3d target = i % 3 == 0 ? a : i % 3 == 1 ? Eigen::Vector3d(0.5 * (a + b)) : Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector3d d = target - o;
    double best = -1;
    for (const MeshQuery& t : singles) {
      const double s = t.ray_hit(o, d);
      if (s >= 0 && (best < 0 || s < best)) best = s;
    }
    ASSERT_EQ(q.ray_hit(o, d), best) << i;
    hits += best >= 0;
  }
  EXPECT_GT(hits, 300);
}

TEST(MeshQuery, BatchedFormsAgreeWithSinglePoint) {
  const MeshQuery q(uv_sphere(1.0, 12, 24));
  RowMatrixX3f P(1000, 3);
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-2, 2);
  for (int i = 0; i < P.rows(); ++i) P.row(i) << u(rng), u(rng), u(rng);
  const Eigen::VectorXf d = q.distances(P), sd = q.signed_distances(P);
  for (int i = 0; i < P.rows(); ++i) {
    const Eigen::Vector3d p = P.row(i).cast<double>().transpose();
    EXPECT_FLOAT_EQ(d[i], static_cast<float>(q.distance(p)));
    EXPECT_FLOAT_EQ(sd[i], static_cast<float>(q.signed_distance(p)));
  }
}

TEST(MeshQuery, RejectsEmptyMeshAndBadIndices) {
  EXPECT_THROW(MeshQuery(TriMesh{}), std::invalid_argument);
  TriMesh bad = unit_cube();
  bad.F(3, 1) = 8;
  EXPECT_THROW(MeshQuery{bad}, std::invalid_argument);
}

// ---- golden values: every answer of a query, to the last bit -------------------------------

// Doubles in [lo, hi) from a std::mt19937, whose output the standard fixes (the library's
// distributions are implementation-defined), so that the golden hashes are portable.
double uniform(std::mt19937& rng, double lo, double hi) {
  return lo + (hi - lo) * (rng() / 4294967296.0);
}

// An octahedron subdivided `levels` times and pushed out to radius 1 +- `bumps` (sqrt only):
// closed and counter-clockwise seen from outside, 8 * 4^levels faces.
TriMesh bumpy_sphere(int levels, double bumps, std::mt19937& rng) {
  std::vector<Eigen::Vector3d> v = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                    {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  std::vector<Eigen::Vector3i> f = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                    {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto [it, fresh] = mid.emplace(key, static_cast<int>(v.size()));
      if (fresh) v.push_back(0.5 * (v[a] + v[b]));
      return it->second;
    };
    std::vector<Eigen::Vector3i> g;
    for (const auto& t : f) {
      const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
      g.insert(g.end(), {{t[0], ab, ca}, {ab, t[1], bc}, {ca, bc, t[2]}, {ab, bc, ca}});
    }
    f = g;
  }
  TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) {
    m.V.row(i) = (v[i] / v[i].norm() * (1 + uniform(rng, -bumps, bumps))).cast<float>().transpose();
  }
  m.F.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.F.row(i) = f[i].transpose();
  return m;
}

// FNV-1a, 64 bit, over the bytes of values.
struct Fnv {
  uint64_t h = 1469598103934665603ull;
  void add(const void* p, size_t n) {
    const auto* bytes = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ bytes[i]) * 1099511628211ull;
  }
  template <class T>
  void add(const T& x) { add(&x, sizeof(T)); }
};

// A hash of every answer of a query over `m` at points around, near and on it: closedness,
// volume, bounds, distances with closest points and faces, signed distances, ray hits and the
// batched forms.
template <class Query>
uint64_t answers_hash(const TriMesh& m, std::mt19937& rng) {
  const Query q(m);
  Fnv h;
  h.add(q.closed());
  h.add(q.volume());
  h.add(q.bounds().min());
  h.add(q.bounds().max());
  const int n = 1200;
  RowMatrixX3f P(n, 3);
  for (int i = 0; i < n; ++i) {
    // One draw per statement: the order of arguments' evaluation is unspecified.
    const int va = rng() % m.V.rows();
    const int vb = m.F(rng() % m.F.rows(), 0);
    Eigen::Vector3d jitter;
    for (int k = 0; k < 3; ++k) jitter[k] = uniform(rng, -1, 1);
    const Eigen::Vector3d a = m.V.row(va).cast<double>().transpose();
    const Eigen::Vector3d b = m.V.row(vb).cast<double>().transpose();
    Eigen::Vector3d p;
    switch (i % 4) {
      case 0: p = 1.6 * jitter; break;            // around
      case 1: p = a + 0.01 * jitter; break;       // near a vertex
      case 2: p = 0.5 * (a + b) + 0.001 * jitter; break;
      default: p = a; break;                      // on a vertex
    }
    P.row(i) = p.cast<float>().transpose();
    Eigen::Vector3d c;
    int face = -1;
    h.add(q.distance(p, &c, &face));
    h.add(c);
    h.add(face);
    h.add(q.signed_distance(p));
    const Eigen::Vector3d d = i % 3 == 0 ? Eigen::Vector3d(a - p) : jitter;
    h.add(q.ray_hit(p, d));
  }
  const ClosestPoints cp = q.closest_points(P);
  h.add(cp.points.data(), sizeof(float) * cp.points.size());
  h.add(cp.distances.data(), sizeof(float) * cp.distances.size());
  h.add(cp.faces.data(), sizeof(int) * cp.faces.size());
  h.add(cp.barycentric.data(), sizeof(float) * cp.barycentric.size());
  const Eigen::VectorXf sd = q.signed_distances(P), ud = q.distances(P);
  h.add(sd.data(), sizeof(float) * sd.size());
  h.add(ud.data(), sizeof(float) * ud.size());
  return h.h;
}

// The meshes of the golden test: closed bumpy spheres, large enough for several threads, and
// the same with defects (a missing face, a flipped one, a repeated one, a degenerate one), a
// flat bottom at +-0 (ties between signed zeros in the boxes) and the faces shuffled.
std::vector<TriMesh> golden_meshes() {
  std::mt19937 rng(20240601);
  std::vector<TriMesh> out;
  for (int k = 0; k < 8; ++k) {
    TriMesh m = bumpy_sphere(k < 4 ? 3 : 6, 0.05 * (k % 3), rng);  // 512 or 32768 faces
    if (k % 2 == 1) {  // defects
      const Eigen::Index nf = m.F.rows();
      const Eigen::Index degenerate = rng() % nf, flipped = rng() % nf;
      const Eigen::Index from = rng() % nf, to = rng() % nf;
      m.F(degenerate, 1) = m.F(degenerate, 0);
      std::swap(m.F(flipped, 1), m.F(flipped, 2));
      m.F.row(to) = m.F.row(from).eval();  // repeated, and face `to` missing
    }
    if (k % 4 >= 2) {  // a flat bottom at +0 and -0
      for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
        if (m.V(i, 1) < 0.2f) m.V(i, 1) = rng() % 2 ? 0.0f : -0.0f;
      }
    }
    for (Eigen::Index i = m.F.rows() - 1; i > 0; --i) {
      const Eigen::Index j = rng() % (i + 1);
      m.F.row(i).swap(m.F.row(j));
    }
    out.push_back(std::move(m));
  }
  return out;
}

// The hashes of answers_hash() over golden_meshes(), from the MeshQuery before its build was
// made faster (hash-map edge matching, one thread): the index is built differently now, but
// not one answer may change.
TEST(MeshQuery, AnswersMatchGoldenValues) {
  const uint64_t golden[] = {0x238c673bfb62bf75ull, 0x34ab40faafe44befull, 0xeb8efb58fc3dcdb9ull,
                             0x5e788a51305194f3ull, 0xdfa0142719d0cba6ull, 0xfc1685c95327e899ull,
                             0x88db1955b7c787e1ull, 0x08f642028c9159efull};
  const std::vector<TriMesh> meshes = golden_meshes();
  ASSERT_EQ(meshes.size(), std::size(golden));
  for (size_t k = 0; k < meshes.size(); ++k) {
    std::mt19937 rng(100 + static_cast<unsigned>(k));
    EXPECT_EQ(answers_hash<MeshQuery>(meshes[k], rng), golden[k]) << "mesh " << k;
  }
}

// closed() against a count of the directed edges: each must appear once, and its reverse once.
TEST(MeshQuery, ClosedMatchesEdgeCountOnDamagedMeshes) {
  std::mt19937 rng(7);
  int open = 0;
  for (int trial = 0; trial < 60; ++trial) {
    TriMesh m = bumpy_sphere(2, 0.1, rng);
    const int damage = trial % 4;  // 0: none; 1: flip a face; 2: repeat a face; 3: collapse one
    const Eigen::Index f = rng() % m.F.rows(), g = rng() % m.F.rows();
    if (damage == 1) std::swap(m.F(f, 0), m.F(f, 1));
    if (damage == 2) m.F.row(g) = m.F.row(f).eval();
    if (damage == 3) m.F(f, 2) = m.F(f, 0);
    std::map<std::pair<int, int>, int> count;
    for (Eigen::Index i = 0; i < m.F.rows(); ++i) {
      for (int k = 0; k < 3; ++k) ++count[{m.F(i, k), m.F(i, (k + 1) % 3)}];
    }
    bool closed = true;
    for (const auto& [edge, n] : count) {
      const auto twin = count.find({edge.second, edge.first});
      closed = closed && n == 1 && twin != count.end() && twin->second == 1;
    }
    EXPECT_EQ(MeshQuery(m).closed(), closed) << "trial " << trial;
    open += !closed;
  }
  EXPECT_GT(open, 30);
}

// On a closed mesh with shared vertices and edges the nearest distance is the smallest over all
// triangles, and the sign says which side of the surface a point is on: inside exactly when the
// ray from the centre through it meets the (star-shaped) surface beyond it.
TEST(MeshQuery, MatchesBruteForceOnClosedBumpySphere) {
  std::mt19937 rng(8);
  const TriMesh m = bumpy_sphere(4, 0.15, rng);
  const MeshQuery q(m);
  ASSERT_TRUE(q.closed());
  std::vector<MeshQuery> singles;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    TriMesh t;
    t.V.resize(3, 3);
    for (int k = 0; k < 3; ++k) t.V.row(k) = m.V.row(m.F(f, k));
    t.F.resize(1, 3);
    t.F << 0, 1, 2;
    singles.emplace_back(t);
  }
  int inside = 0;
  for (int i = 0; i < 300; ++i) {
    Eigen::Vector3d p;
    for (int k = 0; k < 3; ++k) p[k] = uniform(rng, -1.3, 1.3);
    double best = std::numeric_limits<double>::infinity();
    for (const MeshQuery& s : singles) best = std::min(best, s.distance(p));
    const double sd = q.signed_distance(p);
    ASSERT_NEAR(std::abs(sd), best, 1e-12) << p.transpose();
    const double s = q.ray_hit(Eigen::Vector3d::Zero(), p);  // the surface is at s p
    ASSERT_GT(s, 0);
    if (std::abs(s - 1) > 1e-3) {
      EXPECT_EQ(sd < 0, s > 1) << p.transpose();
      inside += s > 1;
    }
  }
  EXPECT_GT(inside, 50);
}

}  // namespace
}  // namespace imos::io
