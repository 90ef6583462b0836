// Bindings of core/io: meshes (read, write, decimate, Hausdorff distance) and the glTF export
// (bindings/imos/gltf.py wraps it as imos.export_gltf).
// Arrays cross as row-major Eigen matrices: V (#V,3) float32, F (#F,3) int32.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <optional>
#include <utility>

#include "bindings.h"
#include "body/body_model.h"
#include "io/gltf_export.h"
#include "io/mesh.h"
#include "io/motion.h"

namespace py = pybind11;

namespace imos::py_bindings {
namespace {

using Verts = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Faces = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

io::TriMesh make_mesh(const Eigen::Ref<const Verts>& V, const Eigen::Ref<const Faces>& F) {
  io::TriMesh m;
  m.V = V;
  m.F = F;
  return m;
}

}  // namespace

void bind_io(py::module_& m) {
  m.def(
      "read_mesh",
      [](const std::string& path) {
        io::TriMesh mesh = io::read_mesh(path);
        return std::make_pair(std::move(mesh.V), std::move(mesh.F));
      },
      py::arg("path"),
      "Read an OBJ, PLY, STL or OFF triangle mesh.\n\n"
      "Returns (V, F): V (#V,3) float32 positions, F (#F,3) int32 indices (counter-clockwise).\n"
      "Raises imos.IoError naming the file when it is missing, corrupt or empty.");
  m.def(
      "write_mesh",
      [](const std::string& path, const Eigen::Ref<const Verts>& V,
         const Eigen::Ref<const Faces>& F) { io::write_mesh(path, make_mesh(V, F)); },
      py::arg("path"), py::arg("V"), py::arg("F"),
      "Write V (#V,3) float32 and F (#F,3) int32 as OBJ/PLY/STL/OFF (by extension), atomically.");
  m.def(
      "decimate_mesh",
      [](const Eigen::Ref<const Verts>& V, const Eigen::Ref<const Faces>& F, int target,
         std::optional<Eigen::VectorXf> max_edge_length,
         std::optional<Eigen::VectorXf> max_axial_length, std::optional<Verts> edge_axis,
         double max_normal_deviation) {
        io::TriMesh in = make_mesh(V, F);
        io::DecimateOptions opt;
        if (max_edge_length) opt.max_edge_length = std::move(*max_edge_length);
        if (max_axial_length) opt.max_axial_length = std::move(*max_axial_length);
        if (edge_axis) opt.edge_axis = std::move(*edge_axis);
        opt.max_normal_deviation_deg = max_normal_deviation;
        io::TriMesh out;
        {
          // The collapses take seconds on a large mesh; let other Python threads run.
          py::gil_scoped_release release;
          out = io::decimate(in, target, opt);
        }
        return std::make_pair(std::move(out.V), std::move(out.F));
      },
      py::arg("V"), py::arg("F"), py::arg("target_vertices"),
      py::arg("max_edge_length") = py::none(), py::arg("max_axial_length") = py::none(),
      py::arg("edge_axis") = py::none(), py::arg("max_normal_deviation") = 60.0,
      "Quadric-error decimation of a manifold mesh to `target_vertices` vertices.\n\n"
      "V (#V,3) float32, F (#F,3) int32 -> (V', F'), compacted; keeps it manifold and oriented.\n"
      "max_edge_length (#V,) float32: per-vertex longest edge a collapse may leave;\n"
      "max_axial_length (#V,) float32 with edge_axis (#V,3) float32: the same, measured along\n"
      "per-vertex unit axes (e.g. bones);\n"
      "max_normal_deviation: degrees a face normal may turn in one collapse.\n"
      "Deterministic (reseeds rand()).");
  m.def(
      "hausdorff_distance",
      [](const Eigen::Ref<const Verts>& V1, const Eigen::Ref<const Faces>& F1,
         const Eigen::Ref<const Verts>& V2, const Eigen::Ref<const Faces>& F2) {
        io::TriMesh a = make_mesh(V1, F1), b = make_mesh(V2, F2);
        py::gil_scoped_release release;
        return io::hausdorff_distance(a, b);
      },
      py::arg("V1"), py::arg("F1"), py::arg("V2"), py::arg("F2"),
      "Symmetric vertex-to-surface Hausdorff distance between two meshes (in their unit).");
  m.def(
      "export_gltf",
      [](const std::string& path, const body::BodyModel& body, const RowMatrixXf& poses,
         const RowMatrixX3f& transl, const Eigen::VectorXf& betas, float fps, const std::string& intent,
         const std::string& object_name, const RowMatrixX9f& object_rotation,
         const RowMatrixX3f& object_translation, int64_t seed, std::optional<Verts> object_V,
         std::optional<Faces> object_F) {
        Motion mo;
        mo.poses = poses;
        mo.transl = transl;
        mo.betas = betas;
        mo.fps = fps;
        mo.intent = intent;
        mo.object_name = object_name;
        mo.object_rotation = object_rotation;
        mo.object_translation = object_translation;
        mo.contact.setZero(poses.rows(), 2);  // not exported
        mo.seed = seed;
        io::TriMesh obj;
        io::GltfExportOptions opt;
        if (object_V && object_F) {
          obj = make_mesh(*object_V, *object_F);
          opt.object_mesh = &obj;
        }
        py::gil_scoped_release release;
        io::export_gltf(mo, body, path, opt);
      },
      py::arg("path"), py::arg("body"), py::arg("poses"), py::arg("transl"), py::arg("betas"),
      py::arg("fps"), py::arg("intent"), py::arg("object_name"), py::arg("object_rotation"),
      py::arg("object_translation"), py::arg("seed"), py::arg("object_V") = py::none(),
      py::arg("object_F") = py::none(),
      "Write a binary glTF (.glb) of a motion on `body` (see imos.export_gltf): poses (F,165),\n"
      "transl (F,3), betas (10,), object_rotation (F,9) row-major, object_translation (F,3),\n"
      "float32; object_V (#V,3) float32 / object_F (#F,3) int32 for the object node (or None).\n"
      "Raises imos.IoError naming the file and the key.");
}

}  // namespace imos::py_bindings
