// The mesh of each catalog object, in its object frame: metres, y up, the origin at the centre
// of the bottom of its bounding box (it rests on the table at y = 0), the handle (if any)
// towards +x. Its bounding box is the catalog size (ObjectInfo::size), exactly.
//
// Where the meshes come from (docs/objects.md has the table):
// - real meshes, read from the installed package file at first use and scaled to GRAB's size:
//   teapot and duck (Debian assimp-testmodels, Collada), stanfordbunny (npm bunny). When the
//   package file is missing, a procedural stand-in is used and ObjectInfo::mesh_source says so;
// - procedural meshes for the other 48 GRAB objects: exact parametric meshes for the primitives
//   (cube, sphere, cylinder, pyramid, torus) and surfaces of revolution (cup, wineglass, bowl,
//   waterbottle, lightbulb, apple, doorknob); composed objects (mug, hammer, camera, ...) are
//   unions of simple solids given as signed distance functions, contoured into one closed
//   shell on a 0.5-2.2 mm grid;
// - user-added objects: the OBJ that `imos objects add` stored.
//
// Every mesh is closed (each edge in exactly two faces, in opposite directions), outward
// oriented (positive volume) and 2-manifold. Building a composed mesh takes up to a second and
// decimating it a few more, so meshes are cached in memory and on disk ($IMOS_CACHE_DIR/objects,
// else ~/.cache/imos/objects; IMOS_OBJECTS_CACHE=0 turns the disk cache off), keyed by what
// they are made from. The functions are thread-safe.
#ifndef IMOS_OBJECTS_OBJECT_MESH_H_
#define IMOS_OBJECTS_OBJECT_MESH_H_

#include <string>

#include "io/mesh.h"

namespace imos::objects {

/// The full-resolution mesh of a catalog object.
/// @param[in] name  a catalog name (object_catalog())
/// @return #V by 3 positions (metres, object frame), #F by 3 indices (counter-clockwise seen
///   from outside)
/// @throws std::invalid_argument for an unknown object; imos::IoError when a user object's
///   stored mesh cannot be read
io::TriMesh object_mesh(const std::string& name);

/// The mesh simplified to at most `vertices` vertices (quadric decimation with the exact
/// priority queue; IMoS works with 300-vertex object meshes). Meshes already below the target
/// are returned unchanged. On thin rims the normal-flip guard can stall the decimation; it is
/// relaxed (60, 90, 150 degrees) until the target is met.
/// @param[in] vertices  target vertex count, >= 4
/// @throws std::invalid_argument for an unknown object or a target below 4
io::TriMesh object_mesh_decimated(const std::string& name, int vertices = 300);

/// Meshes above this many vertices are exported (glTF) decimated to it: the composed catalog
/// objects have 27k-70k vertices, ~2.5 MB per file for no visible gain.
constexpr int kMaxExportVertices = 20000;
/// The mesh to put in an exported file: object_mesh(), decimated to kMaxExportVertices when larger.
io::TriMesh object_mesh_for_export(const std::string& name);

}  // namespace imos::objects

#endif  // IMOS_OBJECTS_OBJECT_MESH_H_
