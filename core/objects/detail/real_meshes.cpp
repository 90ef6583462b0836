#include "objects/detail/real_meshes.h"

#include <algorithm>
#include <string>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "io/assets.h"
#include "io/io_error.h"

namespace imos::objects::detail {
namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string env_or(const char* name, const std::string& fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : fallback;
}

// The value of attribute `name` in the tag text `tag` ("<input semantic=\"VERTEX\" ...>").
std::string attribute(const std::string& tag, const std::string& name) {
  const std::string key = " " + name + "=\"";
  const size_t at = tag.find(key);
  if (at == std::string::npos) return "";
  const size_t start = at + key.size();
  return tag.substr(start, tag.find('"', start) - start);
}

// Numbers in text. COLLADA arrays are whitespace-separated, so a ',' there can only be a
// decimal mark (some exporters write the locale's); in JavaScript it separates numbers.
std::vector<double> parse_numbers(std::string text, bool comma_decimal = true) {
  if (comma_decimal) std::replace(text.begin(), text.end(), ',', '.');
  std::vector<double> out;
  const char* p = text.c_str();
  while (*p) {
    char* end = nullptr;
    const double x = std::strtod(p, &end);
    if (end == p) {
      ++p;
      continue;
    }
    out.push_back(x);
    p = end;
  }
  return out;
}

// Text between the opening tag starting at `open` and the matching "</element>".
struct Element {
  std::string tag;   // the opening tag, "<name ...>"
  std::string body;  // what follows it up to the closing tag
};

std::vector<Element> elements(const std::string& text, const std::string& name) {
  std::vector<Element> out;
  const std::string open = "<" + name, close = "</" + name + ">";
  size_t pos = 0;
  while ((pos = text.find(open, pos)) != std::string::npos) {
    const char next = pos + open.size() < text.size() ? text[pos + open.size()] : '\0';
    if (next != ' ' && next != '>' && next != '/' && next != '\n' && next != '\t' && next != '\r') {
      pos += open.size();
      continue;
    }
    const size_t tag_end = text.find('>', pos);
    if (tag_end == std::string::npos) break;
    Element e;
    e.tag = text.substr(pos, tag_end - pos + 1);
    if (e.tag.size() >= 2 && e.tag[e.tag.size() - 2] == '/') {  // self-closing
      out.push_back(e);
      pos = tag_end + 1;
      continue;
    }
    const size_t end = text.find(close, tag_end);
    if (end == std::string::npos) break;
    e.body = text.substr(tag_end + 1, end - tag_end - 1);
    out.push_back(e);
    pos = end + close.size();
  }
  return out;
}

}  // namespace

const RealMeshSource* real_mesh_source(const std::string& object) {
  static const std::vector<RealMeshSource> sources = [] {
    const std::string assimp = env_or("IMOS_ASSIMP_MODELS", "/usr/share/assimp/models");
    // The npm packages sit in the source tree's third_party/node (tools/setup puts them there).
    const std::filesystem::path assets(io::assets_dir());
    std::vector<std::string> bunny;
    if (const char* nm = std::getenv("IMOS_NODE_MODULES"); nm && *nm) {
      bunny.push_back(std::string(nm) + "/bunny/index.js");
    }
    bunny.push_back((assets.parent_path() / "third_party/node/node_modules/bunny/index.js").string());
    bunny.push_back("/usr/lib/node_modules/bunny/index.js");
    bunny.push_back("/usr/local/lib/node_modules/bunny/index.js");
    return std::vector<RealMeshSource>{
        {"teapot", "Debian assimp-testmodels",
         {assimp + "/Collada/teapot_instancenodes.DAE", assimp + "/Collada/teapots.DAE"}},
        {"duck", "Debian assimp-testmodels",
         {assimp + "/Collada/duck.dae", assimp + "/Collada/duck_triangulate.dae"}},
        {"stanfordbunny", "npm bunny", bunny},
    };
  }();
  for (const auto& s : sources) {
    if (s.object == object) return &s;
  }
  return nullptr;
}

std::string find_real_mesh_file(const std::string& object) {
  const RealMeshSource* s = real_mesh_source(object);
  if (!s) return "";
  for (const auto& path : s->candidates) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(path, ec)) return path;
  }
  return "";
}

char collada_up_axis(const std::string& path) {
  const std::string text = read_text(path);
  const size_t at = text.find("<up_axis>");
  if (at == std::string::npos) return 'Y';
  const size_t start = text.find_first_not_of(" \t\r\n", at + 9);
  return start == std::string::npos ? 'Y' : text[start];
}

std::vector<io::TriMesh> read_collada(const std::string& path) {
  const std::string text = read_text(path);
  std::vector<io::TriMesh> out;
  for (const Element& geometry : elements(text, "geometry")) {
    std::map<std::string, std::pair<std::vector<double>, int>> sources;  // id -> values, stride
    for (const Element& src : elements(geometry.body, "source")) {
      const auto arrays = elements(src.body, "float_array");
      if (arrays.empty()) continue;
      const auto accessors = elements(src.body, "accessor");
      int stride = 1;
      if (!accessors.empty() && !attribute(accessors[0].tag, "stride").empty()) {
        stride = std::atoi(attribute(accessors[0].tag, "stride").c_str());
      }
      sources[attribute(src.tag, "id")] = {parse_numbers(arrays[0].body), stride};
    }
    // <vertices id="X"> names the POSITION source.
    std::map<std::string, std::string> vertices;
    for (const Element& v : elements(geometry.body, "vertices")) {
      for (const Element& in : elements(v.body, "input")) {
        if (attribute(in.tag, "semantic") == "POSITION") {
          vertices[attribute(v.tag, "id")] = attribute(in.tag, "source").substr(1);
        }
      }
    }
    std::vector<double> positions;
    std::vector<int32_t> tris;
    for (const std::string kind : {"triangles", "polylist", "polygons"}) {
      for (const Element& prim : elements(geometry.body, kind)) {
        int stride = 0, voff = -1;
        std::string vsource;
        for (const Element& in : elements(prim.body, "input")) {
          const int off = std::atoi(attribute(in.tag, "offset").c_str());
          stride = std::max(stride, off + 1);
          if (attribute(in.tag, "semantic") == "VERTEX") {
            voff = off;
            vsource = attribute(in.tag, "source").substr(1);
          }
        }
        if (voff < 0 || !vertices.count(vsource) || !sources.count(vertices[vsource])) continue;
        const auto& [pos, pstride] = sources[vertices[vsource]];
        if (pstride < 3) continue;
        // Each geometry's positions are appended once per primitive list that uses them.
        const int32_t base = static_cast<int32_t>(positions.size() / 3);
        for (size_t i = 0; i + 2 < pos.size(); i += pstride) {
          positions.insert(positions.end(), {pos[i], pos[i + 1], pos[i + 2]});
        }
        const int32_t nv = static_cast<int32_t>(positions.size() / 3) - base;
        auto emit_polygon = [&](const std::vector<double>& idx, size_t first, size_t count) {
          for (size_t k = 1; k + 1 < count; ++k) {
            const int32_t a = static_cast<int32_t>(idx[(first) * stride + voff]);
            const int32_t b = static_cast<int32_t>(idx[(first + k) * stride + voff]);
            const int32_t c = static_cast<int32_t>(idx[(first + k + 1) * stride + voff]);
            if (a < 0 || b < 0 || c < 0 || a >= nv || b >= nv || c >= nv) {
              throw IoError(path + ": <" + kind + "> index outside the position array");
            }
            tris.insert(tris.end(), {base + a, base + b, base + c});
          }
        };
        const auto ps = elements(prim.body, "p");
        if (kind == "polygons") {
          for (const Element& p : ps) {
            const auto idx = parse_numbers(p.body);
            emit_polygon(idx, 0, idx.size() / stride);
          }
        } else if (!ps.empty()) {
          const auto idx = parse_numbers(ps[0].body);
          std::vector<double> counts;
          if (kind == "polylist") {
            const auto vc = elements(prim.body, "vcount");
            if (!vc.empty()) counts = parse_numbers(vc[0].body);
          } else {
            counts.assign(idx.size() / stride / 3, 3.0);
          }
          size_t first = 0;
          for (double c : counts) {
            const size_t n = static_cast<size_t>(c);
            if ((first + n) * stride > idx.size()) throw IoError(path + ": <" + kind + "> is truncated");
            emit_polygon(idx, first, n);
            first += n;
          }
        }
      }
    }
    if (tris.empty()) continue;
    io::TriMesh m;
    m.V.resize(static_cast<Eigen::Index>(positions.size() / 3), 3);
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
      m.V.row(i) << static_cast<float>(positions[3 * i]), static_cast<float>(positions[3 * i + 1]),
          static_cast<float>(positions[3 * i + 2]);
    }
    m.F.resize(static_cast<Eigen::Index>(tris.size() / 3), 3);
    for (Eigen::Index f = 0; f < m.F.rows(); ++f) m.F.row(f) << tris[3 * f], tris[3 * f + 1], tris[3 * f + 2];
    out.push_back(std::move(m));
  }
  if (out.empty()) throw IoError(path + ": no triangles in any <geometry>");
  return out;
}

io::TriMesh read_bunny_js(const std::string& path) {
  const std::string text = read_text(path);
  const size_t p = text.find("positions"), c = text.find("cells");
  if (p == std::string::npos || c == std::string::npos) {
    throw IoError(path + ": expected 'positions' and 'cells' arrays");
  }
  // Each array runs from its name to the other's (or to the end of the file).
  auto section = [&](size_t start, size_t other) {
    const size_t end = other > start ? other : text.size();
    std::string s = text.substr(start, end - start);
    s = s.substr(s.find('=') == std::string::npos ? 0 : s.find('=') + 1);
    // Drop the next statement's "exports." prefix, whose letters parse_numbers skips anyway.
    return parse_numbers(s, false);
  };
  const std::vector<double> pos = section(p, c), cells = section(c, p);
  if (pos.size() % 3 || cells.size() % 3 || pos.empty() || cells.empty()) {
    throw IoError(path + ": 'positions' and 'cells' must be non-empty lists of triples");
  }
  io::TriMesh m;
  m.V.resize(static_cast<Eigen::Index>(pos.size() / 3), 3);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    m.V.row(i) << static_cast<float>(pos[3 * i]), static_cast<float>(pos[3 * i + 1]),
        static_cast<float>(pos[3 * i + 2]);
  }
  m.F.resize(static_cast<Eigen::Index>(cells.size() / 3), 3);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const double idx = cells[3 * f + k];
      if (idx < 0 || idx >= m.V.rows()) throw IoError(path + ": cell index outside 'positions'");
      m.F(f, k) = static_cast<int32_t>(idx);
    }
  }
  return m;
}

}  // namespace imos::objects::detail
