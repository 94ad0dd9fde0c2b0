#include "viz/mesh_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <omp.h>

namespace semfuse::viz {

std::pair<Eigen::Vector3d, Eigen::Vector3d> meshBounds(
    const std::vector<const core::TriangleMesh*>& meshes) {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -lo;
  for (const auto* m : meshes)
    for (const auto& v : m->vertices) {
      lo = lo.cwiseMin(v.cast<double>());
      hi = hi.cwiseMax(v.cast<double>());
    }
  if (!(lo.array() <= hi.array()).all()) throw std::invalid_argument("meshBounds: no vertices");
  return {lo, hi};
}

core::RigidTransform overviewCamera(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                    const Eigen::Vector3d& up, const core::PinholeIntrinsics& K,
                                    double azimuth_deg, double elevation_deg) {
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  const double radius = 0.5 * (hi - lo).norm();
  // Any horizontal reference direction perpendicular to up.
  Eigen::Vector3d ref = std::abs(up.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  ref = (ref - ref.dot(up) * up).normalized();
  const Eigen::Vector3d side = up.cross(ref);
  const double az = azimuth_deg * M_PI / 180, el = elevation_deg * M_PI / 180;
  const Eigen::Vector3d dir =
      (std::cos(el) * (std::cos(az) * ref + std::sin(az) * side) + std::sin(el) * up).normalized();
  const double half_fov = std::atan(0.5 * std::min(K.width / K.fx, K.height / K.fy));
  return lookAtCamera(centre + dir * (radius / std::sin(half_fov)), centre, up);
}

core::RigidTransform lookAtCamera(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                  const Eigen::Vector3d& up) {
  const Eigen::Vector3d d = target - eye;
  if (d.norm() < 1e-9) throw std::invalid_argument("lookAtCamera: eye and target coincide");
  const Eigen::Vector3d z = d.normalized();
  const Eigen::Vector3d x_raw = z.cross(up);
  if (x_raw.norm() < 1e-6) throw std::invalid_argument("lookAtCamera: view direction is parallel to up");
  const Eigen::Vector3d x = x_raw.normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);  // image y points down
  R.col(2) = z;
  return core::RigidTransform(R, eye);
}

core::ColorImage renderMeshes(const std::vector<const core::TriangleMesh*>& meshes,
                              const core::PinholeIntrinsics& K,
                              const core::RigidTransform& T_world_camera) {
  const int W = K.width, H = K.height;
  core::ColorImage image(W, H, 3, 255);
  std::vector<float> zbuf(static_cast<size_t>(W) * H, std::numeric_limits<float>::infinity());
  const core::RigidTransform T_cw = T_world_camera.inverse();
  const Eigen::Matrix3f R = T_cw.rotation().cast<float>();
  const Eigen::Vector3f t = T_cw.translation().cast<float>();
  std::vector<std::vector<Eigen::Vector3f>> cameras(meshes.size());
  for (size_t m = 0; m < meshes.size(); ++m) {
    const auto& vertices = meshes[m]->vertices;
    std::vector<Eigen::Vector3f>& cam = cameras[m];
    cam.resize(vertices.size());
#pragma omp parallel for schedule(static)
    for (int64_t i = 0; i < static_cast<int64_t>(cam.size()); ++i) cam[size_t(i)] = R * vertices[size_t(i)] + t;
  }
  // Each thread draws every triangle into its own rows only (bands of kBand rows, dealt out in
  // turn), so that a pixel sees the triangles in mesh order whatever the thread count: the same
  // image as one thread draws. Most triangles cover a pixel or two, so a thread skips the
  // others' right after projecting them.
  constexpr int kBand = 8;
#pragma omp parallel
  {
    const int threads = omp_get_num_threads(), me = omp_get_thread_num();
    const auto mine = [&](int v) { return (v / kBand) % threads == me; };
    for (size_t m = 0; m < meshes.size(); ++m) {
      const core::TriangleMesh* mesh = meshes[m];
      const std::vector<Eigen::Vector3f>& cam = cameras[m];
      for (const Eigen::Vector3i& tri : mesh->triangles) {
        const Eigen::Vector3f& a = cam[tri[0]];
        const Eigen::Vector3f& b = cam[tri[1]];
        const Eigen::Vector3f& c = cam[tri[2]];
        if (a.z() < 0.05f || b.z() < 0.05f || c.z() < 0.05f) continue;
        auto proj = [&](const Eigen::Vector3f& p) {
          return Eigen::Vector2f(K.fx * p.x() / p.z() + K.cx, K.fy * p.y() / p.z() + K.cy);
        };
        const Eigen::Vector2f pa = proj(a), pb = proj(b), pc = proj(c);
        const int u0 = std::max(0, static_cast<int>(std::floor(std::min({pa.x(), pb.x(), pc.x()}))));
        const int u1 = std::min(W - 1, static_cast<int>(std::ceil(std::max({pa.x(), pb.x(), pc.x()}))));
        const int v0 = std::max(0, static_cast<int>(std::floor(std::min({pa.y(), pb.y(), pc.y()}))));
        const int v1 = std::min(H - 1, static_cast<int>(std::ceil(std::max({pa.y(), pb.y(), pc.y()}))));
        bool any_row = false;
        for (int v = v0; v <= v1 && !any_row; ++v) any_row = mine(v);
        if (!any_row || u0 > u1) continue;
        const Eigen::Vector3f n = (b - a).cross(c - a);
        const float nn = n.norm();
        if (nn <= 0) continue;
        // Headlight: light along the view ray to the triangle's centre, two-sided.
        const Eigen::Vector3f view = ((a + b + c) / 3).normalized();
        const float shade = 0.25f + 0.75f * std::abs(n.dot(view)) / nn;
        Eigen::Vector3f rgb(170, 170, 170);
        if (!mesh->vertex_colors.empty()) {
          rgb.setZero();
          for (int k = 0; k < 3; ++k)
            for (int ch = 0; ch < 3; ++ch) rgb[ch] += mesh->vertex_colors[tri[k]][ch] / 3.f;
        }
        const Eigen::Vector3f col = rgb * shade;
        const float area = (pb.x() - pa.x()) * (pc.y() - pa.y()) - (pc.x() - pa.x()) * (pb.y() - pa.y());
        if (std::abs(area) < 1e-12f) continue;
        for (int v = v0; v <= v1; ++v) {
          if (!mine(v)) continue;
          for (int u = u0; u <= u1; ++u) {
            const float px = u, py = v;
            const float w0 = ((pb.x() - px) * (pc.y() - py) - (pc.x() - px) * (pb.y() - py)) / area;
            const float w1 = ((pc.x() - px) * (pa.y() - py) - (pa.x() - px) * (pc.y() - py)) / area;
            const float w2 = 1 - w0 - w1;
            if (w0 < 0 || w1 < 0 || w2 < 0) continue;
            // Perspective-correct depth: interpolate 1/z in screen space.
            const float inv_z = w0 / a.z() + w1 / b.z() + w2 / c.z();
            const float z = 1 / inv_z;
            float& zb = zbuf[static_cast<size_t>(v) * W + u];
            if (z >= zb) continue;
            zb = z;
            for (int ch = 0; ch < 3; ++ch)
              image(u, v, ch) = static_cast<uint8_t>(std::min(255.f, col[ch]));
          }
        }
      }
    }
  }
  return image;
}

}  // namespace semfuse::viz
