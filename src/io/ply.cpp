#include "io/ply.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "core/error.h"
#include "core/atomic_file.h"

// Format: Greg Turk's PLY description (paulbourke.net/dataformats/ply). We write the subset
// every mesh viewer reads (float x y z, optional uchar red green blue, faces as a uchar-counted
// int list); we read any scalar property types, skip unknown properties and elements, and
// fan-triangulate polygons.
static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "ply.cpp writes binary_little_endian by copying memory: little-endian hosts only");

namespace semfuse::io {

namespace {

enum class PlyType { kInt8, kUInt8, kInt16, kUInt16, kInt32, kUInt32, kFloat32, kFloat64 };

bool parseType(const std::string& name, PlyType& type) {
  static const std::pair<const char*, PlyType> kNames[] = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},       {"uchar", PlyType::kUInt8},
      {"uint8", PlyType::kUInt8},    {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUInt16},  {"uint16", PlyType::kUInt16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},    {"uint", PlyType::kUInt32},     {"uint32", PlyType::kUInt32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [n, t] : kNames) {
    if (name == n) {
      type = t;
      return true;
    }
  }
  return false;
}

size_t typeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUInt8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUInt16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUInt32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 0;
}

bool isFloat(PlyType t) { return t == PlyType::kFloat32 || t == PlyType::kFloat64; }

struct Property {
  std::string name;
  PlyType type = PlyType::kFloat32;
  bool is_list = false;
  PlyType count_type = PlyType::kUInt8;
};

struct Element {
  std::string name;
  int64_t count = 0;
  std::vector<Property> properties;
};

/// Reads values of the binary little-endian body, with bounds checks.
class BinaryReader {
 public:
  BinaryReader(const char* begin, const char* end) : p_(begin), end_(end) {}
  bool read(PlyType t, double& v) {
    const size_t n = typeSize(t);
    if (size_t(end_ - p_) < n) return false;
    switch (t) {
      case PlyType::kInt8:
        v = load<int8_t>();
        break;
      case PlyType::kUInt8:
        v = load<uint8_t>();
        break;
      case PlyType::kInt16:
        v = load<int16_t>();
        break;
      case PlyType::kUInt16:
        v = load<uint16_t>();
        break;
      case PlyType::kInt32:
        v = load<int32_t>();
        break;
      case PlyType::kUInt32:
        v = load<uint32_t>();
        break;
      case PlyType::kFloat32:
        v = load<float>();
        break;
      case PlyType::kFloat64:
        v = load<double>();
        break;
    }
    return true;
  }
  size_t remaining() const { return size_t(end_ - p_); }
  bool atEnd() const { return p_ == end_; }

 private:
  template <typename T>
  T load() {
    T value;
    std::memcpy(&value, p_, sizeof(T));
    p_ += sizeof(T);
    return value;
  }
  const char* p_;
  const char* end_;
};

/// Reads whitespace-separated numbers of the ASCII body.
class AsciiReader {
 public:
  AsciiReader(const char* begin, const char* end) : p_(begin), end_(end) {}
  bool read(PlyType t, double& v) {
    skipSpace();
    if (p_ == end_) return false;
    // strtod needs a terminated string: copy the token (short) to a local buffer.
    const char* start = p_;
    while (p_ != end_ && !std::isspace(static_cast<unsigned char>(*p_))) ++p_;
    const std::string token(start, p_);
    char* stop = nullptr;
    v = std::strtod(token.c_str(), &stop);
    if (stop != token.c_str() + token.size()) {
      bad_token_ = token;
      return false;
    }
    if (!isFloat(t) && v != std::floor(v)) {
      bad_token_ = token;
      return false;
    }
    return true;
  }
  size_t remaining() const { return size_t(end_ - p_); }
  bool atEnd() {
    skipSpace();
    return p_ == end_;
  }
  const std::string& badToken() const { return bad_token_; }

 private:
  void skipSpace() {
    while (p_ != end_ && std::isspace(static_cast<unsigned char>(*p_))) ++p_;
  }
  const char* p_;
  const char* end_;
  std::string bad_token_;
};

uint8_t toColor(double v, PlyType t) {
  if (!std::isfinite(v)) return 0;
  if (isFloat(t)) v *= 255.0;  // float colours are in [0, 1] by convention
  return uint8_t(std::clamp(std::lround(v), 0l, 255l));
}

/// Object ids found while reading: the first of kIdProperties that the face element has
/// (one value per triangle), else the first that the vertex element has (one per vertex).
struct IdCapture {
  std::string face_property, vertex_property;
  std::vector<int64_t> triangle_ids, vertex_ids;
};

const std::vector<std::string> kIdProperties = {"object_id", "objectId", "instance_id", "label",
                                                 "category_id", "segment_id"};

/// Index of the first id property `el` has, or −1.
int idProperty(const Element& el) {
  for (const std::string& name : kIdProperties)
    for (size_t p = 0; p < el.properties.size(); ++p)
      if (!el.properties[p].is_list && el.properties[p].name == name) return int(p);
  return -1;
}

/// Reads all element data into `mesh` (and object ids into `ids`, when given); throws
/// core::IoError(path, ...).
template <typename Reader>
void readBody(Reader& in, const std::vector<Element>& elements, const std::string& path,
              bool binary, core::TriangleMesh& mesh, IdCapture* ids) {
  const auto fail = [&path](const std::string& reason) { throw core::IoError(path, reason); };
  for (const Element& el : elements) {
    const bool is_vertex = el.name == "vertex", is_face = el.name == "face";
    // Map the properties we use; everything else is read and dropped.
    int x = -1, y = -1, z = -1, r = -1, g = -1, b = -1, indices = -1;
    for (size_t p = 0; p < el.properties.size(); ++p) {
      const Property& prop = el.properties[p];
      const int pi = int(p);
      if (is_vertex && !prop.is_list) {
        if (prop.name == "x") x = pi;
        if (prop.name == "y") y = pi;
        if (prop.name == "z") z = pi;
        if (prop.name == "red") r = pi;
        if (prop.name == "green") g = pi;
        if (prop.name == "blue") b = pi;
      }
      if (is_face && prop.is_list &&
          (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
        indices = pi;
      }
    }
    if (is_vertex && (x < 0 || y < 0 || z < 0)) fail("vertex element lacks x, y or z");
    if (is_face && indices < 0) fail("face element lacks a vertex_indices list");
    const bool colors = is_vertex && r >= 0 && g >= 0 && b >= 0;
    const int id = ids && (is_vertex || is_face) ? idProperty(el) : -1;
    if (id >= 0) (is_face ? ids->face_property : ids->vertex_property) = el.properties[size_t(id)].name;
    if (el.properties.empty()) continue;  // records of nothing: no data to skip

    // Every record takes at least this many bytes (binary) or characters (ASCII: a digit and a
    // separator per value), so a count the rest of the file cannot hold is caught before we
    // allocate for it.
    size_t min_record = 0;
    for (const Property& prop : el.properties) {
      min_record += binary ? typeSize(prop.is_list ? prop.count_type : prop.type) : 2;
    }
    if (min_record > 0 && uint64_t(el.count) > in.remaining() / min_record + 1) {
      fail("truncated: element '" + el.name + "' declares " + std::to_string(el.count) +
           " records but the file is too short for them");
    }
    if (is_vertex) {
      mesh.vertices.reserve(mesh.vertices.size() + size_t(el.count));
      if (colors) mesh.vertex_colors.reserve(mesh.vertices.capacity());
    }
    if (is_face) mesh.triangles.reserve(mesh.triangles.size() + size_t(el.count));

    std::vector<double> scalars(el.properties.size());
    std::vector<int64_t> polygon;
    for (int64_t rec = 0; rec < el.count; ++rec) {
      for (size_t p = 0; p < el.properties.size(); ++p) {
        const Property& prop = el.properties[p];
        const auto where = [&] {
          return " (element '" + el.name + "' record " + std::to_string(rec) + ", property '" +
                 prop.name + "')";
        };
        const auto readValue = [&](PlyType t, double& v) {
          if (in.read(t, v)) return;
          if constexpr (std::is_same_v<Reader, AsciiReader>) {
            if (!in.badToken().empty())
              fail("not a valid number '" + in.badToken() + "'" + where());
          }
          fail("truncated: unexpected end of file" + where());
        };
        if (!prop.is_list) {
          readValue(prop.type, scalars[p]);
          continue;
        }
        double count_value = 0;
        readValue(prop.count_type, count_value);
        if (count_value < 0) fail("negative list length" + where());
        const int64_t count = int64_t(count_value);
        const size_t min_item = binary ? typeSize(prop.type) : 2;
        if (uint64_t(count) > in.remaining() / min_item + 1) {
          fail("truncated: list of " + std::to_string(count) + " values" + where());
        }
        const bool keep = int(p) == indices;
        if (keep) polygon.resize(size_t(count));
        for (int64_t n = 0; n < count; ++n) {
          double v = 0;
          readValue(prop.type, v);
          if (keep) polygon[size_t(n)] = int64_t(v);
        }
      }
      if (is_vertex) {
        mesh.vertices.emplace_back(float(scalars[size_t(x)]), float(scalars[size_t(y)]),
                                   float(scalars[size_t(z)]));
        if (colors) {
          mesh.vertex_colors.push_back(
              {toColor(scalars[size_t(r)], el.properties[size_t(r)].type),
               toColor(scalars[size_t(g)], el.properties[size_t(g)].type),
               toColor(scalars[size_t(b)], el.properties[size_t(b)].type)});
        }
        if (id >= 0) ids->vertex_ids.push_back(int64_t(scalars[size_t(id)]));
      } else if (is_face) {
        if (polygon.size() < 3) {
          fail("face " + std::to_string(rec) + " has " + std::to_string(polygon.size()) +
               " vertices (at least 3 needed)");
        }
        for (const int64_t idx : polygon) {
          if (idx < 0 || idx > std::numeric_limits<int32_t>::max()) {
            fail("face " + std::to_string(rec) + " has vertex index " + std::to_string(idx));
          }
        }
        for (size_t t = 1; t + 1 < polygon.size(); ++t) {  // fan triangulation
          mesh.triangles.emplace_back(int(polygon[0]), int(polygon[t]), int(polygon[t + 1]));
          if (id >= 0) ids->triangle_ids.push_back(int64_t(scalars[size_t(id)]));
        }
      }
    }
  }
  if (!in.atEnd()) {
    fail("unexpected data after the last element (" + std::to_string(in.remaining()) +
         " bytes): the header's counts do not match the body");
  }
}

std::vector<std::string> splitWords(const std::string& line) {
  std::istringstream s(line);
  return {std::istream_iterator<std::string>(s), std::istream_iterator<std::string>()};
}

}  // namespace

void writePly(const std::string& path, const core::TriangleMesh& mesh) {
  const size_t nv = mesh.vertices.size();
  const bool colors = !mesh.vertex_colors.empty();
  if (colors && mesh.vertex_colors.size() != nv) {
    throw std::invalid_argument("writePly: " + std::to_string(mesh.vertex_colors.size()) +
                                " vertex colours for " + std::to_string(nv) + " vertices");
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    if (t.minCoeff() < 0 || size_t(t.maxCoeff()) >= nv) {
      throw std::invalid_argument("writePly: triangle index out of range (" + std::to_string(nv) +
                                  " vertices)");
    }
  }
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by semfuse\n";
  header += "element vertex " + std::to_string(nv) + "\n";
  header += "property float x\nproperty float y\nproperty float z\n";
  if (colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  header += "element face " + std::to_string(mesh.triangles.size()) + "\n";
  header += "property list uchar int vertex_indices\nend_header\n";

  const size_t vertex_bytes = 3 * sizeof(float) + (colors ? 3 : 0);
  const size_t face_bytes = 1 + 3 * sizeof(int32_t);
  std::string body(nv * vertex_bytes + mesh.triangles.size() * face_bytes, '\0');
  char* p = body.data();
  for (size_t v = 0; v < nv; ++v) {
    std::memcpy(p, mesh.vertices[v].data(), 3 * sizeof(float));
    p += 3 * sizeof(float);
    if (colors) {
      std::memcpy(p, mesh.vertex_colors[v].data(), 3);
      p += 3;
    }
  }
  for (const Eigen::Vector3i& t : mesh.triangles) {
    *p++ = 3;
    const int32_t idx[3] = {t[0], t[1], t[2]};
    std::memcpy(p, idx, sizeof(idx));
    p += sizeof(idx);
  }

  core::writeAtomically(path, [&](const std::string& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out)
      throw core::IoError(path, "cannot open for writing: " + std::string(std::strerror(errno)));
    out.write(header.data(), std::streamsize(header.size()));
    out.write(body.data(), std::streamsize(body.size()));
    out.close();
    if (!out) throw core::IoError(path, "write failed (disk full?)");
  });
}

namespace {

core::TriangleMesh readPlyFile(const std::string& path, IdCapture* ids) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw core::IoError(path, "cannot open: " + std::string(std::strerror(errno)));
  const std::string data((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  if (file.bad()) throw core::IoError(path, "read failed");

  // Header: lines up to and including "end_header".
  size_t pos = 0;
  const auto nextLine = [&](std::string& line) {
    const size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) return false;
    line = data.substr(pos, eol - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = eol + 1;
    return true;
  };
  std::string line;
  if (!nextLine(line) || line != "ply")
    throw core::IoError(path, "not a PLY file (no 'ply' magic)");
  std::string format;
  std::vector<Element> elements;
  bool ended = false;
  int line_no = 1;
  while (nextLine(line)) {
    ++line_no;
    const auto bad = [&](const std::string& what) {
      throw core::IoError(path, "malformed PLY header, line " + std::to_string(line_no) + ": " +
                                    what + " ('" + line + "')");
    };
    const std::vector<std::string> w = splitWords(line);
    if (w.empty()) continue;
    if (w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      ended = true;
      break;
    }
    if (w[0] == "format") {
      if (w.size() != 3) bad("expected 'format <type> 1.0'");
      if (w[1] != "ascii" && w[1] != "binary_little_endian" && w[1] != "binary_big_endian") {
        bad("unknown format");
      }
      if (w[2] != "1.0") bad("unsupported version");
      format = w[1];
    } else if (w[0] == "element") {
      if (w.size() != 3) bad("expected 'element <name> <count>'");
      char* stop = nullptr;
      errno = 0;
      const long long count = std::strtoll(w[2].c_str(), &stop, 10);
      if (*stop != '\0' || count < 0 || errno == ERANGE) bad("invalid element count");
      elements.push_back({w[1], int64_t(count), {}});
    } else if (w[0] == "property") {
      if (elements.empty()) bad("property before any element");
      Property prop;
      if (w.size() == 5 && w[1] == "list") {
        prop.is_list = true;
        if (!parseType(w[2], prop.count_type) || isFloat(prop.count_type))
          bad("bad list count type");
        if (!parseType(w[3], prop.type)) bad("unknown type");
        prop.name = w[4];
      } else if (w.size() == 3) {
        if (!parseType(w[1], prop.type)) bad("unknown type");
        prop.name = w[2];
      } else {
        bad("expected 'property <type> <name>' or 'property list <type> <type> <name>'");
      }
      elements.back().properties.push_back(prop);
    } else {
      bad("unknown keyword");
    }
  }
  if (!ended) throw core::IoError(path, "truncated PLY header (no end_header)");
  if (format.empty()) throw core::IoError(path, "PLY header has no format line");
  if (format == "binary_big_endian") {
    throw core::IoError(path,
                        "binary_big_endian PLY is not supported (use little-endian or ascii)");
  }
  if (std::none_of(elements.begin(), elements.end(),
                   [](const Element& e) { return e.name == "vertex"; })) {
    throw core::IoError(path, "PLY file has no vertex element");
  }

  core::TriangleMesh mesh;
  const char* begin = data.data() + pos;
  const char* end = data.data() + data.size();
  if (format == "ascii") {
    AsciiReader in(begin, end);
    readBody(in, elements, path, /*binary=*/false, mesh, ids);
  } else {
    BinaryReader in(begin, end);
    readBody(in, elements, path, /*binary=*/true, mesh, ids);
  }
  const int64_t nv = int64_t(mesh.vertices.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    if (tri.minCoeff() < 0 || tri.maxCoeff() >= nv) {
      throw core::IoError(path, "triangle " + std::to_string(t) + " references vertex " +
                                    std::to_string(tri.maxCoeff()) + " but there are only " +
                                    std::to_string(nv) + " vertices");
    }
  }
  return mesh;
}

}  // namespace

core::TriangleMesh readPly(const std::string& path) { return readPlyFile(path, nullptr); }

PlyObjectIds readPlyObjectIds(const std::string& path) {
  IdCapture ids;
  PlyObjectIds out;
  out.mesh = readPlyFile(path, &ids);
  if (!ids.face_property.empty()) {
    out.property = "face " + ids.face_property;
    out.triangle_ids = std::move(ids.triangle_ids);
  } else if (!ids.vertex_property.empty()) {
    // A triangle takes the id two or three of its vertices share, else its first vertex's.
    out.property = "vertex " + ids.vertex_property;
    for (const Eigen::Vector3i& t : out.mesh.triangles) {
      const int64_t a = ids.vertex_ids[size_t(t[0])], b = ids.vertex_ids[size_t(t[1])],
                    c = ids.vertex_ids[size_t(t[2])];
      out.triangle_ids.push_back(b == c ? b : a);
    }
  }
  return out;
}

}  // namespace semfuse::io
