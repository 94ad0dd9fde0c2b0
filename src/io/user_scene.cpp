#include "io/user_scene.h"

#include "core/error.h"
#include "core/palette.h"
#include "io/internal/text.h"
#include "io/ply.h"

#include <nlohmann/json.hpp>
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

namespace semfuse::io {

namespace {

std::string lowerExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

/// Object index of `name`, adding it on first sight.
uint32_t objectIndex(core::LabelledMesh& m, std::map<std::string, uint32_t>& index, const std::string& name) {
  const auto [it, added] = index.emplace(name, uint32_t(m.object_names.size()));
  if (added) m.object_names.push_back(name);
  return it->second;
}

core::LabelledMesh readObj(const std::string& path) {
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  config.mtl_search_path = std::filesystem::path(path).parent_path().string();
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    std::string error = reader.Error();
    while (!error.empty() && (error.back() == '\n' || error.back() == '\r')) error.pop_back();
    throw core::IoError(path, "not a readable OBJ file: " + (error.empty() ? std::string("parse error") : error));
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  core::LabelledMesh m;
  for (size_t i = 0; i + 2 < attrib.vertices.size(); i += 3)
    m.mesh.vertices.emplace_back(attrib.vertices[i], attrib.vertices[i + 1], attrib.vertices[i + 2]);
  std::map<std::string, uint32_t> index;
  const std::string stem = std::filesystem::path(path).stem().string();
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    const auto& indices = shape.mesh.indices;
    if (indices.empty()) continue;
    const uint32_t object = objectIndex(m, index, shape.name.empty() ? stem : shape.name);
    size_t offset = 0;
    for (const unsigned char corners : shape.mesh.num_face_vertices) {
      if (corners == 3) {
        Eigen::Vector3i t;
        for (int c = 0; c < 3; ++c) {
          const int v = indices[offset + size_t(c)].vertex_index;
          if (v < 0 || size_t(v) >= m.mesh.vertices.size())
            throw core::IoError(path, "object '" + shape.name + "' has a face with vertex index " +
                                          std::to_string(v + 1) + " of " + std::to_string(m.mesh.vertices.size()));
          t[c] = v;
        }
        m.mesh.triangles.push_back(t);
        m.triangle_object.push_back(object);
      }
      offset += corners;
    }
  }
  if (m.mesh.triangles.empty()) throw core::IoError(path, "the OBJ file has no faces");
  return m;
}

core::LabelledMesh readPlyScene(const std::string& path) {
  PlyObjectIds ply = readPlyObjectIds(path);
  core::LabelledMesh m;
  m.mesh = std::move(ply.mesh);
  if (m.mesh.triangles.empty()) throw core::IoError(path, "the PLY file has no faces");
  std::map<std::string, uint32_t> index;
  if (ply.triangle_ids.empty()) {
    const uint32_t object = objectIndex(m, index, std::filesystem::path(path).stem().string());
    m.triangle_object.assign(m.mesh.triangles.size(), object);
  } else {
    for (const int64_t id : ply.triangle_ids) m.triangle_object.push_back(objectIndex(m, index, std::to_string(id)));
  }
  return m;
}

}  // namespace

core::LabelledMesh readLabelledMesh(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw core::IoError(path, "no such file");
  const std::string ext = lowerExtension(path);
  core::LabelledMesh m;
  if (ext == ".obj") {
    m = readObj(path);
  } else if (ext == ".ply") {
    m = readPlyScene(path);
  } else {
    throw core::IoError(path, "unknown mesh format '" + ext + "' (expected .obj or .ply)");
  }
  for (size_t i = 0; i < m.mesh.vertices.size(); ++i)
    if (!m.mesh.vertices[i].allFinite())
      throw core::IoError(path, "vertex " + std::to_string(i + 1) + " is not finite");
  return m;
}

core::ClassMap readClassMap(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::IoError(path, "cannot open the class map");
  core::ClassMap map;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (!j.is_object()) throw core::IoError(path, "expected a JSON object with \"rules\"");
    for (const auto& [key, value] : j.items())
      if (key != "classes" && key != "rules" && key != "default")
        throw core::IoError(path, "unknown key \"" + key + "\" (expected classes, rules, default)");
    map.classes = j.contains("classes") ? j.at("classes").get<std::vector<std::string>>() : core::sscnetClasses();
    if (!j.contains("rules") || !j.at("rules").is_array())
      throw core::IoError(path, "\"rules\" must be an array of {\"pattern\": ..., \"class\": ...}");
    for (const auto& rule : j.at("rules"))
      map.rules.push_back({rule.at("pattern").get<std::string>(), rule.at("class").get<std::string>()});
    map.default_class = j.value("default", std::string());
  } catch (const nlohmann::json::exception& e) {
    throw core::IoError(path, std::string("invalid class map: ") + e.what());
  }
  try {
    map.validate();
  } catch (const std::invalid_argument& e) {
    throw core::IoError(path, e.what());
  }
  return map;
}

std::vector<core::RigidTransform> readPoseList(const std::string& path) {
  std::vector<core::RigidTransform> poses;
  for (const internal::TextRecord& r : internal::readRecords(path, /*skip_comments=*/true)) {
    if (r.tokens.size() != 12 && r.tokens.size() != 16)
      throw core::IoError(path, "line " + std::to_string(r.line) + ": expected 12 (3×4) or 16 (4×4) numbers, got " +
                                    std::to_string(r.tokens.size()));
    const std::vector<double> v = internal::parseNumbers(r, 0, r.tokens.size(), path, "a pose");
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (size_t e = 0; e < v.size(); ++e) m(int(e / 4), int(e % 4)) = v[e];
    try {
      poses.push_back(core::RigidTransform::fromMatrix(m, "pose"));
    } catch (const std::invalid_argument& e) {
      throw core::IoError(path, "line " + std::to_string(r.line) + ": " + e.what());
    }
  }
  if (poses.empty()) throw core::IoError(path, "no pose in the file");
  return poses;
}

}  // namespace semfuse::io
