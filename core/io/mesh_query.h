// Distance queries against a triangle mesh through an AABB tree: the closest surface point of
// each query point, its distance, and the signed distance for closed meshes (negative inside).
// The choreographer uses it for hand-object penetration and finger closing; the object catalog
// uses it to turn meshes into signed distance fields.
//
// A MeshQuery owns a copy of the mesh (positions as double) and a bounding-volume hierarchy over
// its triangles: building costs O(#F log #F), a query O(log #F) on average. Queries are const and
// thread-safe; the batched forms run in parallel over the points (math::parallel_for). The build
// runs in parallel too (per face, per vertex, and the tree's two halves), on arrays that live on
// huge pages (io/detail/huge_page_allocator.h): ~30 ms for 116k faces on two cores. It gives the
// same index whatever the thread count, so every answer is the same to the last bit.
//
// Sign: angle-weighted pseudo-normals (Baerentzen and Aanaes, "Signed distance computation using
// the angle weighted pseudonormal", IEEE TVCG 11(3), 2005). The sign at p is the sign of
// (p - c) . n, where c is the closest point and n the pseudo-normal of the feature c lies on
// (the face normal inside a face, the sum of the two face normals on an edge, the
// angle-weighted vertex normal at a vertex). It is exact for a closed, consistently oriented
// (counter-clockwise seen from outside), non-self-intersecting mesh, including meshes made of
// several disjoint closed shells. On an open mesh it still gives which side of the nearest
// surface a point is on, which is only meaningful near the surface. `closed()` tells which case
// applies.
#ifndef IMOS_IO_MESH_QUERY_H_
#define IMOS_IO_MESH_QUERY_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "io/detail/huge_page_allocator.h"
#include "io/mesh.h"
#include "math/types.h"

namespace imos::io {

/// The closest surface points of N query points.
struct ClosestPoints {
  RowMatrixX3f points;        ///< (N,3) float32, closest point on the surface, mesh units
  Eigen::VectorXf distances;  ///< (N,) float32, unsigned distance to it, >= 0
  Eigen::VectorXi faces;      ///< (N,) int32, index of the triangle holding the closest point
  RowMatrixX3f barycentric;   ///< (N,3) float32, its barycentric coordinates in that triangle
};

/// An AABB tree over the triangles of a mesh, answering closest-point and signed-distance
/// queries.
class MeshQuery {
 public:
  /// Builds the tree.
  /// @param[in] mesh  #V by 3 positions, #F by 3 indices (counter-clockwise seen from outside)
  /// @throws std::invalid_argument when the mesh has no triangle or an index is out of range
  explicit MeshQuery(const TriMesh& mesh);

  /// Closest surface point of each query point.
  /// @param[in] P  (N,3) float32 query points, mesh units
  /// @return points, distances, faces and barycentric coordinates, one row per query point
  ClosestPoints closest_points(const Eigen::Ref<const RowMatrixX3f>& P) const;

  /// Unsigned distance from each query point to the surface.
  /// @param[in] P  (N,3) float32 query points
  /// @return (N,) float32 distances, mesh units
  Eigen::VectorXf distances(const Eigen::Ref<const RowMatrixX3f>& P) const;

  /// Signed distance of each query point: negative inside, positive outside (see the header
  /// comment for when the sign is exact).
  /// @param[in] P  (N,3) float32 query points
  /// @return (N,) float32 signed distances, mesh units
  Eigen::VectorXf signed_distances(const Eigen::Ref<const RowMatrixX3f>& P) const;

  /// Single-point forms (double precision), for inner loops that already iterate over points.
  /// @param[out] closest  when not null, the closest surface point
  /// @param[out] face     when not null, the index of its triangle
  double distance(const Eigen::Vector3d& p, Eigen::Vector3d* closest = nullptr,
                  int* face = nullptr) const;
  double signed_distance(const Eigen::Vector3d& p) const;

  /// Nearest intersection of the ray o + s d, s >= 0, with the triangles (Moller-Trumbore, both
  /// faces): its s, in units of |d|, or -1 when the ray misses. The tree only culls the
  /// triangles whose (slightly enlarged) boxes the ray misses, so the answer is bit for bit the
  /// test over every triangle.
  double ray_hit(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const;

  /// True when every edge is shared by exactly two faces, in opposite directions (a closed,
  /// consistently oriented 2-manifold): then the signed distance is exact.
  bool closed() const { return closed_; }
  /// Signed volume (divergence theorem), mesh units cubed; positive for outward normals.
  double volume() const { return volume_; }
  /// Bounding box of the mesh.
  const Eigen::AlignedBox3d& bounds() const { return nodes_.front().box; }
  int num_faces() const { return static_cast<int>(tri_.size()); }

 private:
  // The index's arrays are filled once, right after allocation: huge pages make that cheap.
  template <class T>
  using Array = std::vector<T, detail::HugePageAllocator<T>>;
  // Where on a triangle the closest point lies: a vertex, an edge or the interior.
  enum class Feature : uint8_t { kV0, kV1, kV2, kE01, kE12, kE20, kFace };
  struct Hit {
    double sqdist;
    int face;
    Feature feature;
    Eigen::Vector3d point;
    Eigen::Vector3d bary;
  };
  struct Triangle {
    Eigen::Vector3d a, b, c;
  };
  struct Node {
    Eigen::AlignedBox3d box;
    int begin = 0, end = 0;     // triangle range in order_ (leaves)
    int left = -1, right = -1;  // children (inner nodes)
  };

  // A triangle while the tree is built: its centroid, and its index in the mesh.
  struct BuildItem {
    Eigen::Vector3d centroid;
    int face;
  };
  // Fills node `id` and its subtree over items[begin, end), which it reorders; the top
  // `parallel_depth` levels build their two halves on two threads. Returns the node after the
  // subtree.
  int build(int id, int begin, int end, BuildItem* items, int parallel_depth);
  void query(int node, const Eigen::Vector3d& p, Hit* best) const;
  void ray_query(int node, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double* best) const;
  Hit closest(const Eigen::Vector3d& p) const;
  Eigen::Vector3d pseudo_normal(const Hit& hit) const;
  Eigen::Vector3d edge_normal(int f, int k) const;

  Array<Triangle> tri_;
  Array<int> order_;
  Array<Node> nodes_;  // preorder: a node's left child follows it
  // Pseudo-normals: per face (unit), per vertex (angle-weighted); an edge's is the sum of its
  // two faces' normals (edge_normal()).
  Array<Eigen::Vector3d> face_normal_;
  Array<Eigen::Vector3d> vertex_normal_;
  // #F by 3: the face across edge k of face f (corner k to k+1), at 3 f + k; -1 where the edge
  // is not shared by exactly two faces in opposite directions.
  Array<int32_t> twin_face_;
  // #F by 3: the vertex at corner k of face f, at 3 f + k (where edge 3 f + k starts).
  Array<int32_t> corner_vertex_;
  bool closed_ = false;
  double volume_ = 0;
};

}  // namespace imos::io

#endif  // IMOS_IO_MESH_QUERY_H_
