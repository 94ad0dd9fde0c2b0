#pragma once
/// @file NumPy views and conversions of the library's types for the Python module. Volumes are
/// [z, y, x(, label)] C-order arrays over the library's own storage (x fastest), read-only,
/// kept alive by the Python object that owns the storage.

#include "core/camera.h"
#include "core/grid.h"
#include "core/image.h"
#include "core/triangle_mesh.h"

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

namespace semfuse::python {

namespace py = pybind11;

template <typename T>
using CArray = py::array_t<T, py::array::c_style | py::array::forcecast>;

/// `a` as a C-contiguous array of T with the given shape (−1: any extent); throws ValueError
/// naming `what` for another number of dimensions or extent, and for non-float depth (metres
/// are expected: an integer image is almost always millimetres).
template <typename T>
CArray<T> asArray(const py::array& a, const std::string& what, std::vector<py::ssize_t> shape) {
  if (!a) throw py::value_error(what + ": not an array");
  auto describe = [](const std::vector<py::ssize_t>& s) {
    std::string out = "(";
    for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + (s[i] < 0 ? std::string("any") : std::to_string(s[i]));
    return out + ")";
  };
  std::vector<py::ssize_t> got(a.shape(), a.shape() + a.ndim());
  bool ok = got.size() == shape.size();
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || shape[i] == got[i];
  if (!ok) throw py::value_error(what + ": expected shape " + describe(shape) + ", got " + describe(got));
  if (std::is_floating_point_v<T> && what == "depth" && a.dtype().kind() != 'f')
    throw py::value_error("depth: expected floating-point metres, got dtype " + std::string(py::str(a.dtype())) +
                          " (divide a millimetre image by 1000)");
  return CArray<T>::ensure(a);
}

inline py::array vectorArray(const Eigen::Vector3d& v) {
  py::array_t<double> out(3);
  for (int i = 0; i < 3; ++i) out.mutable_at(i) = v[i];
  return out;
}

inline py::array matrixArray(const Eigen::Matrix4d& m) {
  py::array_t<double> out({4, 4});
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out.mutable_at(r, c) = m(r, c);
  return out;
}

inline void makeReadOnly(py::array& a) { a.attr("flags").attr("writeable") = false; }

/// A read-only [z, y, x(, channels)] view of a per-voxel vector owned by `owner`.
template <typename T>
py::array volumeView(const std::vector<T>& v, const core::Grid& g, py::handle owner, int channels = 1) {
  std::vector<py::ssize_t> shape = {g.dims.z(), g.dims.y(), g.dims.x()};
  if (channels > 1) shape.push_back(channels);
  if (v.size() != size_t(g.numVoxels()) * size_t(channels))
    throw std::logic_error("volume of " + std::to_string(v.size()) + " values on grid " + g.describe());
  py::array a = py::array_t<T>(shape, v.data(), owner);
  makeReadOnly(a);
  return a;
}

/// A new [z, y, x(, channels)] array holding a copy of `v`.
template <typename T>
py::array volumeCopy(const std::vector<T>& v, const core::Grid& g, int channels = 1) {
  std::vector<py::ssize_t> shape = {g.dims.z(), g.dims.y(), g.dims.x()};
  if (channels > 1) shape.push_back(channels);
  py::array_t<T> a(shape);
  std::copy(v.begin(), v.end(), a.mutable_data());
  return std::move(a);
}

/// A read-only [h, w(, c)] view of an image owned by `owner`.
template <typename T>
py::array imageView(const core::Image<T>& image, py::handle owner) {
  std::vector<py::ssize_t> shape = {image.height(), image.width()};
  if (image.channels() > 1) shape.push_back(image.channels());
  py::array a = py::array_t<T>(shape, image.data(), owner);
  makeReadOnly(a);
  return a;
}

/// (vertices (N, 3) float32, faces (M, 3) int32, colours (N, 3) uint8 or None).
inline py::tuple meshArrays(const core::TriangleMesh& m) {
  py::array_t<float> v({py::ssize_t(m.vertices.size()), py::ssize_t(3)});
  py::array_t<int32_t> f({py::ssize_t(m.triangles.size()), py::ssize_t(3)});
  for (size_t i = 0; i < m.vertices.size(); ++i)
    for (int a = 0; a < 3; ++a) v.mutable_at(py::ssize_t(i), a) = m.vertices[i][a];
  for (size_t i = 0; i < m.triangles.size(); ++i)
    for (int a = 0; a < 3; ++a) f.mutable_at(py::ssize_t(i), a) = m.triangles[i][a];
  py::object colours = py::none();
  if (!m.vertex_colors.empty()) {
    py::array_t<uint8_t> c({py::ssize_t(m.vertex_colors.size()), py::ssize_t(3)});
    for (size_t i = 0; i < m.vertex_colors.size(); ++i)
      for (int a = 0; a < 3; ++a) c.mutable_at(py::ssize_t(i), a) = m.vertex_colors[i][size_t(a)];
    colours = c;
  }
  return py::make_tuple(v, f, colours);
}

inline py::array voxelCenters(const core::Grid& g, const py::array& ijk) {
  const auto idx = asArray<double>(ijk, "ijk", {-1, 3});
  py::array_t<double> out({idx.shape(0), py::ssize_t(3)});
  for (py::ssize_t n = 0; n < idx.shape(0); ++n) {
    const Eigen::Vector3d c = g.voxelCenter(0, 0, 0) + g.voxel_size_m * Eigen::Vector3d(idx.at(n, 0), idx.at(n, 1), idx.at(n, 2));
    for (int a = 0; a < 3; ++a) out.mutable_at(n, a) = c[a];
  }
  return std::move(out);
}

/// Intrinsics from (fx, fy, cx, cy), a 3×3 K or a dict with those keys, for w × h images.
inline core::PinholeIntrinsics intrinsicsFrom(const py::object& o, int w, int h) {
  core::PinholeIntrinsics k;
  k.width = w;
  k.height = h;
  if (py::isinstance<py::dict>(o)) {
    const py::dict d = o.cast<py::dict>();
    for (const char* key : {"fx", "fy", "cx", "cy"})
      if (!d.contains(key)) throw py::value_error(std::string("intrinsics: missing '") + key + "'");
    k.fx = d["fx"].cast<double>();
    k.fy = d["fy"].cast<double>();
    k.cx = d["cx"].cast<double>();
    k.cy = d["cy"].cast<double>();
    return k;
  }
  const auto a = CArray<double>::ensure(o);
  if (!a) throw py::value_error("intrinsics: expected (fx, fy, cx, cy), a 3x3 matrix or a dict");
  if (a.ndim() == 1 && a.shape(0) == 4) {
    k.fx = a.at(0), k.fy = a.at(1), k.cx = a.at(2), k.cy = a.at(3);
  } else if (a.ndim() == 2 && a.shape(0) == 3 && a.shape(1) == 3) {
    if (a.at(0, 1) != 0 || a.at(1, 0) != 0 || a.at(2, 0) != 0 || a.at(2, 1) != 0 || a.at(2, 2) != 1)
      throw py::value_error("intrinsics: not a pinhole matrix [fx 0 cx; 0 fy cy; 0 0 1]");
    k.fx = a.at(0, 0), k.fy = a.at(1, 1), k.cx = a.at(0, 2), k.cy = a.at(1, 2);
  } else {
    throw py::value_error("intrinsics: expected (fx, fy, cx, cy), a 3x3 matrix or a dict");
  }
  return k;
}

inline py::dict intrinsicsDict(const core::PinholeIntrinsics& k) {
  py::dict d;
  d["fx"] = k.fx, d["fy"] = k.fy, d["cx"] = k.cx, d["cy"] = k.cy, d["width"] = k.width, d["height"] = k.height;
  return d;
}

/// (xmin, ymin, zmin, xmax, ymax, zmax) as two corners (core::boxFromCorners: ValueError unless
/// 6 finite numbers with each min below its max).
inline std::pair<Eigen::Vector3d, Eigen::Vector3d> boundsFrom(const py::object& o) {
  try {
    return core::boxFromCorners(o.cast<std::vector<double>>());
  } catch (const std::invalid_argument& e) {
    throw py::value_error(std::string("bounds: ") + e.what());
  }
}

}  // namespace semfuse::python
