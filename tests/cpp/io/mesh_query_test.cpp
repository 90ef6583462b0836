// Tests for io/mesh_query.h: closest points and signed distances against analytic shapes (a
// sphere, a cube) and against brute force over a random triangle soup.
#include "io/mesh_query.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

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

// The tree finds the same nearest distance as a brute-force scan.
TEST(MeshQuery, MatchesBruteForceOnTriangleSoup) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  TriMesh soup;
  const int nf = 500;
  soup.V.resize(3 * nf, 3);
  soup.F.resize(nf, 3);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3f c(u(rng), u(rng), u(rng));
    for (int k = 0; k < 3; ++k) {
      soup.V.row(3 * f + k) = (c + 0.1f * Eigen::Vector3f(u(rng), u(rng), u(rng))).transpose();
    }
    soup.F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  }
  const MeshQuery q(soup);
  EXPECT_FALSE(q.closed());
  // Brute force: the distance to each triangle by dense barycentric sampling is an upper bound;
  // a single-triangle MeshQuery gives the exact value.
  std::vector<MeshQuery> singles;
  for (int f = 0; f < nf; ++f) {
    TriMesh t;
    t.V.resize(3, 3);
    for (int k = 0; k < 3; ++k) t.V.row(k) = soup.V.row(3 * f + k);
    t.F.resize(1, 3);
    t.F << 0, 1, 2;
    singles.emplace_back(t);
  }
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
  TriMesh soup;
  const int nf = 500;
  soup.V.resize(3 * nf, 3);
  soup.F.resize(nf, 3);
  for (int f = 0; f < nf; ++f) {
    const Eigen::Vector3f c(u(rng), u(rng), u(rng));
    for (int k = 0; k < 3; ++k) soup.V.row(3 * f + k) = (c + 0.1f * Eigen::Vector3f(u(rng), u(rng), u(rng))).transpose();
    soup.F.row(f) << 3 * f, 3 * f + 1, 3 * f + 2;
  }
  const MeshQuery q(soup);
  std::vector<MeshQuery> singles;
  for (int f = 0; f < nf; ++f) {
    TriMesh t;
    t.V = soup.V.middleRows(3 * f, 3);
    t.F.resize(1, 3);
    t.F << 0, 1, 2;
    singles.emplace_back(t);
  }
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

}  // namespace
}  // namespace imos::io
