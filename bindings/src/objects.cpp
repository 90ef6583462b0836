// Bindings of core/objects (the catalog, object meshes, artists' props) and of io::MeshQuery
// (closest points and signed distance; it lives here until io.cpp takes it over).
// Arrays cross as row-major Eigen matrices: V (#V,3) float32, F (#F,3) int32, P (N,3) float32.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <optional>
#include <utility>

#include "bindings.h"
#include "io/mesh_query.h"
#include "objects/catalog.h"
#include "objects/object_mesh.h"

namespace py = pybind11;

namespace imos::py_bindings {
namespace {

using Verts = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
using Faces = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

py::dict to_dict(const objects::ObjectInfo& o) {
  py::dict d;
  d["name"] = o.name;
  d["size"] = py::make_tuple(o.size.x(), o.size.y(), o.size.z());
  d["hands"] = o.hands;
  d["grasp"] = std::string(objects::grasp_name(o.grasp));
  d["intents"] = o.intents;
  d["mesh_source"] = o.mesh_source;
  d["user"] = o.user;
  return d;
}

}  // namespace

void bind_objects(py::module_& m) {
  m.def("intents", &objects::intent_list,
        "The 29 IMoS intents in IMoS's one-hot order (0 offhand ... 28 stamp).");
  m.def(
      "objects",
      [] {
        py::list out;
        for (const auto& o : objects::object_catalog()) out.append(to_dict(o));
        return out;
      },
      "The catalog: one dict per object (the 51 GRAB objects, then user-added ones) with name,\n"
      "size (x, y, z) metres (y up), hands (1 or 2), grasp, intents, mesh_source, user.");
  m.def(
      "find_object", [](const std::string& name) { return to_dict(objects::find_object(name)); },
      py::arg("name"), "The catalog dict of one object; ValueError for an unknown name.");
  m.def("objects_for", &objects::objects_for, py::arg("intent"),
        "Names of the objects that support `intent`, in catalog order; ValueError for an unknown intent.");
  m.def("supports", &objects::supports, py::arg("object"), py::arg("intent"),
        "Whether `object` supports `intent`; ValueError for an unknown object or intent.");
  m.def(
      "object_mesh",
      [](const std::string& name, int vertices) {
        io::TriMesh mesh;
        {
          // Building a composed mesh takes seconds the first time (then it is cached).
          py::gil_scoped_release release;
          mesh = vertices > 0 ? objects::object_mesh_decimated(name, vertices)
                              : objects::object_mesh(name);
        }
        return std::make_pair(std::move(mesh.V), std::move(mesh.F));
      },
      py::arg("name"), py::arg("vertices") = 0,
      "The object's mesh as (V, F): V (#V,3) float32 metres in the object frame (bottom centre\n"
      "at the origin, y up, handle towards +x), F (#F,3) int32 counter-clockwise. vertices > 0\n"
      "gives the quadric decimation to at most that many vertices (IMoS uses 300).");
  m.def(
      "object_mesh_for_export",
      [](const std::string& name) {
        io::TriMesh mesh;
        {
          py::gil_scoped_release release;
          mesh = objects::object_mesh_for_export(name);
        }
        return std::make_pair(std::move(mesh.V), std::move(mesh.F));
      },
      py::arg("name"), "(V, F) as object_mesh(), decimated to 20,000 vertices when larger (for glTF files).");
  m.def("user_objects_dir", &objects::user_objects_dir,
        "Where `add_object` stores artists' props ($IMOS_USER_OBJECTS, else ~/.local/share/imos/objects).");
  m.def(
      "add_object",
      [](const std::string& name, const std::string& path, const std::vector<std::string>& intents,
         int hands, std::optional<std::string> grasp, float scale, bool z_up, bool replace) {
        objects::AddObjectOptions opt;
        opt.intents = intents;
        opt.hands = hands;
        if (grasp) opt.grasp = objects::parse_grasp(*grasp);
        opt.scale = scale;
        opt.z_up = z_up;
        opt.replace = replace;
        return to_dict(objects::add_user_object(name, path, opt));
      },
      py::arg("name"), py::arg("path"), py::arg("intents") = std::vector<std::string>{},
      py::arg("hands") = 0, py::arg("grasp") = py::none(), py::arg("scale") = 1.0f,
      py::arg("z_up") = false, py::arg("replace") = false,
      "Copy an artist's mesh (OBJ/PLY/STL/OFF) into the user object directory and return its\n"
      "catalog dict (see `imos objects add`).");

  py::class_<io::MeshQuery>(m, "MeshQuery",
                            "AABB tree over a triangle mesh: closest points and signed distance.")
      .def(py::init([](const Eigen::Ref<const Verts>& V, const Eigen::Ref<const Faces>& F) {
             io::TriMesh mesh;
             mesh.V = V;
             mesh.F = F;
             py::gil_scoped_release release;
             return std::make_unique<io::MeshQuery>(mesh);
           }),
           py::arg("V"), py::arg("F"), "Build the tree over V (#V,3) float32 and F (#F,3) int32.")
      .def(
          "closest_points",
          [](const io::MeshQuery& q, const Eigen::Ref<const RowMatrixX3f>& P) {
            io::ClosestPoints c;
            {
              py::gil_scoped_release release;
              c = q.closest_points(P);
            }
            return py::make_tuple(std::move(c.points), std::move(c.distances),
                                  std::move(c.faces), std::move(c.barycentric));
          },
          py::arg("P"),
          "(points (N,3), distances (N,), faces (N,) int32, barycentric (N,3)) for P (N,3) float32.")
      .def("distances", &io::MeshQuery::distances, py::arg("P"),
           py::call_guard<py::gil_scoped_release>(), "Unsigned distances (N,) for P (N,3).")
      .def("signed_distances", &io::MeshQuery::signed_distances, py::arg("P"),
           py::call_guard<py::gil_scoped_release>(),
           "Signed distances (N,) for P (N,3): negative inside (exact for closed meshes).")
      .def_property_readonly("closed", &io::MeshQuery::closed,
                             "True when the mesh is closed and consistently oriented.")
      .def_property_readonly("volume", &io::MeshQuery::volume, "Signed volume (mesh units cubed).");
}

}  // namespace imos::py_bindings
