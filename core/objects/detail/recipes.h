// The procedural meshes of the GRAB objects: one recipe per object, in centimetres (the unit
// the shapes are designed in), y up, resting on y = 0, the handle (if any) towards +x. The
// caller (object_mesh.cpp) fits the result to the catalog size in metres.
#ifndef IMOS_OBJECTS_DETAIL_RECIPES_H_
#define IMOS_OBJECTS_DETAIL_RECIPES_H_

#include <string>

#include "io/mesh.h"

namespace imos::objects::detail {

/// True for the 51 GRAB object names.
bool has_recipe(const std::string& name);

/// The procedural mesh of a GRAB object (for teapot, duck and stanfordbunny: the stand-in used
/// when the real mesh's package is missing). Closed, outward oriented, centimetres.
/// @throws std::invalid_argument when there is no recipe for `name`
io::TriMesh procedural_mesh(const std::string& name);

/// Turns meshes made of several closed, possibly intersecting shells (a real mesh whose handle
/// and spout are separate pieces) into one closed shell: the union of the shells' solids,
/// contoured with cell `h` (mesh units). Open pieces are capped first; `smooth` Loop
/// subdivision steps round off a low-poly source.
io::TriMesh union_of_shells(const io::TriMesh& mesh, double h, int smooth = 0);

}  // namespace imos::objects::detail

#endif  // IMOS_OBJECTS_DETAIL_RECIPES_H_
