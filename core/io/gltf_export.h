// The core's own glTF 2.0 exporter (tinygltf): a Motion on a BodyModel as one binary .glb with a
// skinned, animated SMPL-X character and, optionally, the held object. It serves the CLI and
// Python (`imos.export_gltf`); the Blender add-on exports through Blender's own exporter instead
// (docs/blender.md). docs/gltf.md describes the file; tests/gltf/validate.mjs checks it.
//
// What the file holds (glTF frame = SMPL-X model frame: metres, Y up, facing +Z):
// - nodes: `root` (non-deforming, identity, the parent of `pelvis`), the 55 SMPL-X joints named
//   as body/joint_names.h with the body model's parents, the skinned mesh node `body` (a scene
//   root, no transform: glTF ignores a skinned mesh node's transform) and, with an object mesh,
//   the object node (a scene root);
// - joint rest TRS: translation = the shaped rest joint minus its parent's (pelvis: the rest
//   pelvis itself, relative to `root` at the origin), no rotation, unit scale; so every joint's
//   local rotation is exactly the SMPL-X local rotation (reference/blender-gltf.md §2.2, §6.2);
// - the body mesh with the shape baked in: POSITION = v_template + shapedirs . betas, NORMAL
//   (area-weighted, of the rest mesh), the SMPL-X triangles, and the LBS weights as
//   JOINTS_n/WEIGHTS_n sets (all non-zero weights, largest first; see gltf_export.cpp);
//   inverse bind matrices from the shaped rest joints (translations by -J_j);
// - one animation, named "<intent>_<object>" (the non-empty parts; "motion" when both are
//   empty): a rotation channel per joint (quaternions of the local axis-angle poses), the pelvis
//   translation channel (transl + the shaped rest pelvis, exactly where body::forward puts the
//   pelvis) and, with an object, its rotation and translation. Keys at t = frame / fps, LINEAR
//   (STEP for a one-frame motion). `animations[0].extras` carries intent, object_name, seed, fps
//   and betas.
//
// Posing the file's skeleton at any key and skinning reproduces body::forward's joints and
// vertices to float precision, except for pose correctives: a body model with `posedirs` gets
// them from body::forward but not from the glTF (they are not exported as morph targets).
//
// Layering note: this is the one file of io/ that uses body/ (the body model and its shaped
// rest pose); both are in the imos_core library.
#ifndef IMOS_IO_GLTF_EXPORT_H_
#define IMOS_IO_GLTF_EXPORT_H_

#include <string>

#include "io/io_error.h"
#include "io/mesh.h"
#include "io/motion.h"

namespace imos::body {
struct BodyModel;
}

namespace imos::io {

/// Knobs of export_gltf().
struct GltfExportOptions {
  /// The held object's mesh in its own frame (metres), or null for no object node. It is placed
  /// at object_rotation / object_translation of each frame.
  const TriMesh* object_mesh = nullptr;
  /// Node and mesh name of the object; empty: motion.object_name, else "object".
  std::string object_name;
};

/// Writes a binary glTF 2.0 (.glb) of `motion` on `body`, atomically: the file is written to a
/// temporary file beside `path` and renamed over it, so a failed export never leaves a partial
/// (or any new) file.
///
/// @param[in] motion   a motion of F >= 1 frames (validated: shapes, finiteness, fps > 0)
/// @param[in] body     a body model (validated); its betas (first 10) shape the exported mesh
/// @param[in] path     the .glb to write
/// @param[in] options  the object mesh and its name
/// @throws IoError naming `path` and the field: an invalid motion ("x.glb: key 'poses': ..."),
///   a body model that does not match the 55-joint motion (naming the body file and key), a
///   bad object mesh (empty, non-finite or an index out of range), or a path that cannot be
///   written.
void export_gltf(const Motion& motion, const body::BodyModel& body, const std::string& path,
                 const GltfExportOptions& options = {});

}  // namespace imos::io

#endif  // IMOS_IO_GLTF_EXPORT_H_
