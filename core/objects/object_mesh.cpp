#include "objects/object_mesh.h"

#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "io/binary_mesh.h"
#include "objects/catalog.h"
#include "objects/detail/mesh_generator_hash.h"
#include "objects/detail/real_meshes.h"
#include "objects/detail/recipes.h"
#include "objects/detail/sdf.h"
#include "objects/detail/shapes.h"

namespace imos::objects {
namespace {

using io::TriMesh;
using detail::Vec3;

// Cell of the union contouring for real meshes made of several shells, in centimetres.
constexpr double kRealMeshCell = 0.15;

// A real mesh as the package stores it, turned Y-up with the handle at +x and made one closed
// shell, in centimetres at the catalog size.
TriMesh real_mesh(const ObjectInfo& info) {
  const std::string& path = info.mesh_path;
  TriMesh m;
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  if (info.name == "stanfordbunny") {
    m = detail::read_bunny_js(path);  // Y-up, facing -x
  } else {
    m = detail::read_collada(path).front();
    const char up = detail::collada_up_axis(path);
    if (up == 'Z') T.linear() << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // (x, y, z) -> (x, z, -y)
    if (up == 'X') T.linear() << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // (x, y, z) -> (-y, x, z)
    // The 3ds Max teapot has its spout at +x: turn it so that the handle is at +x.
    if (info.name == "teapot") T = detail::rot_y(180) * T;
  }
  m = detail::transformed(m, T);
  const double diag = (m.V.colwise().maxCoeff() - m.V.colwise().minCoeff()).norm();
  // Collada splits vertices per normal and texture coordinate: merge them again.
  m = detail::weld(m, 1e-5 * diag);
  m = detail::fit_to_size(m, 100.0 * info.size.cast<double>());
  if (detail::signed_volume(m) < 0) m = detail::flipped(m);
  // The teapot's lid, handle and spout are separate open pieces: unite them into one shell,
  // smoothing its 4-segment facets on the way.
  if (!detail::is_closed(m) || detail::components(m).size() > 1) {
    m = detail::union_of_shells(m, kRealMeshCell, 2);
  }
  return m;
}

TriMesh build(const ObjectInfo& info) {
  TriMesh cm;
  if (!info.mesh_path.empty()) {
    cm = real_mesh(info);
  } else {
    cm = detail::procedural_mesh(info.name);
  }
  return detail::fit_to_size(cm, info.size.cast<double>());
}

// ---- disk cache -----------------------------------------------------------------------------
// Contouring a composed object takes up to a second and decimating it a few more, so built
// meshes are kept in a cache directory as binary mesh files (io/binary_mesh.h), keyed by
// everything they depend on: the code that builds them (IMOS_MESH_GENERATOR_HASH, a hash of the
// sources of objects/ and of the stages below it, and of the toolchain, made by the build), the
// catalog size and, for real meshes, the source file's size and modification time. The same
// code rebuilt finds its meshes again; changed code never sees the old ones. Set
// IMOS_OBJECTS_CACHE=0 to bypass the cache.

// Bump when the meshes change for a reason the generator hash misses (a new system libm, say).
constexpr const char* kMeshVersion = "objects-2";

std::string cache_dir() {
  if (const char* c = std::getenv("IMOS_OBJECTS_CACHE"); c && std::string(c) == "0") return "";
  if (const char* d = std::getenv("IMOS_CACHE_DIR"); d && *d) return std::string(d) + "/objects";
  if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return std::string(x) + "/imos/objects";
  if (const char* h = std::getenv("HOME"); h && *h) return std::string(h) + "/.cache/imos/objects";
  return "";
}

// FNV-1a, 64 bit.
uint64_t fnv1a(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

std::string cache_key(const ObjectInfo& info) {
  std::string k = std::string(kMeshVersion) + "|" + IMOS_MESH_GENERATOR_HASH + "|" + info.name;
  char buf[96];
  std::snprintf(buf, sizeof(buf), "|%.6f,%.6f,%.6f", info.size.x(), info.size.y(), info.size.z());
  k += buf;
  if (!info.mesh_path.empty()) {
    struct stat st;
    if (::stat(info.mesh_path.c_str(), &st) == 0) {
      k += "|" + info.mesh_path + "|" + std::to_string(st.st_size) + "|" +
           std::to_string(static_cast<long long>(st.st_mtime));
    }
  }
  std::snprintf(buf, sizeof(buf), "%016llx", static_cast<unsigned long long>(fnv1a(k)));
  return buf;
}

// Only closed meshes are stored (store_cached), and the file's header and checksum catch a
// truncated, corrupt or foreign file, which is then rebuilt. A full mesh must also have the
// catalog size, a decimated one at most `max_vertices`.
bool load_cached(const std::string& path, const ObjectInfo& info, int max_vertices, TriMesh* out) {
  std::error_code ec;
  if (path.empty() || !std::filesystem::is_regular_file(path, ec)) return false;
  try {
    TriMesh m = io::read_binary_mesh(path);
    if (max_vertices > 0) {
      if (m.V.rows() > max_vertices) return false;
    } else {
      const Eigen::Vector3f ext = m.V.colwise().maxCoeff() - m.V.colwise().minCoeff();
      if (!((ext - info.size).cwiseAbs().maxCoeff() < 1e-4f)) return false;
    }
    *out = std::move(m);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

void store_cached(const std::string& path, const TriMesh& m) {
  if (path.empty() || !detail::is_closed(m)) return;
  try {
    std::error_code ec;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path(), ec);
    io::write_binary_mesh(path, m);
  } catch (const std::exception&) {
    // A read-only or full cache only costs time.
  }
}

std::string cache_path(const ObjectInfo& info, const std::string& what) {
  const std::string dir = cache_dir();
  return dir.empty() ? "" : dir + "/" + info.name + "-" + what + "-" + cache_key(info) + ".mesh";
}

// Quadric decimation refuses collapses that turn a face by more than its normal-deviation
// guard; on thin rims (bowl, wineglass) that can stall it above the target, so the guard is
// relaxed step by step until the target is met. Every collapse comes from the exact queue: the
// random phase of io::decimate's default rounds off cube corners and wing tips at 300 vertices.
TriMesh decimate_to(const TriMesh& full, int vertices) {
  TriMesh m;
  io::DecimateOptions options;
  options.exact = true;
  for (double deviation : {60.0, 90.0, 150.0}) {
    options.max_normal_deviation_deg = deviation;
    m = io::decimate(full, vertices, options);
    if (m.V.rows() <= vertices) break;
  }
  return m;
}

std::mutex g_mutex;
std::map<std::string, TriMesh> g_full;
std::map<std::pair<std::string, int>, TriMesh> g_decimated;

}  // namespace

TriMesh object_mesh(const std::string& name) {
  const ObjectInfo& info = find_object(name);
  // User objects are read each time: `objects add --replace` may change them under us.
  if (info.user) return io::read_mesh(info.mesh_path);
  std::lock_guard<std::mutex> lock(g_mutex);
  auto it = g_full.find(name);
  if (it == g_full.end()) {
    const std::string path = cache_path(info, "full");
    TriMesh m;
    if (!load_cached(path, info, 0, &m)) {
      m = build(info);
      store_cached(path, m);
    }
    it = g_full.emplace(name, std::move(m)).first;
  }
  return it->second;
}

TriMesh object_mesh_for_export(const std::string& name) {
  TriMesh m = object_mesh(name);
  return m.V.rows() > kMaxExportVertices ? object_mesh_decimated(name, kMaxExportVertices) : m;
}

TriMesh object_mesh_decimated(const std::string& name, int vertices) {
  if (vertices < 4) {
    throw std::invalid_argument("object_mesh_decimated: vertices must be >= 4, got " +
                                std::to_string(vertices));
  }
  const ObjectInfo& info = find_object(name);
  if (info.user) {
    TriMesh full = io::read_mesh(info.mesh_path);
    return full.V.rows() <= vertices ? full : decimate_to(full, vertices);
  }
  const TriMesh full = object_mesh(name);
  if (full.V.rows() <= vertices) return full;
  std::lock_guard<std::mutex> lock(g_mutex);
  const auto key = std::make_pair(name, vertices);
  auto it = g_decimated.find(key);
  if (it == g_decimated.end()) {
    const std::string path = cache_path(info, std::to_string(vertices));
    TriMesh m;
    if (!load_cached(path, info, vertices, &m)) {
      m = decimate_to(full, vertices);
      // A decimation that stalled above the target is not kept: a fixed decimater may do better.
      if (m.V.rows() <= vertices) store_cached(path, m);
    }
    it = g_decimated.emplace(key, std::move(m)).first;
  }
  return it->second;
}

}  // namespace imos::objects
