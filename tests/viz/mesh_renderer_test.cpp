#include "viz/mesh_renderer.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <random>

namespace semfuse::viz {
namespace {

core::PinholeIntrinsics camera() {
  core::PinholeIntrinsics K;
  K.width = 64;
  K.height = 48;
  K.fx = K.fy = 50;
  K.cx = 31.5;
  K.cy = 23.5;
  return K;
}

core::TriangleMesh square(float z, std::array<uint8_t, 3> rgb) {
  core::TriangleMesh m;
  m.vertices = {{-1, -1, z}, {1, -1, z}, {1, 1, z}, {-1, 1, z}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.vertex_colors.assign(4, rgb);
  return m;
}

TEST(MeshRenderer, NearerSurfaceHidesFartherAndBackgroundIsWhite) {
  const core::TriangleMesh near_red = square(2.f, {255, 0, 0});
  const core::TriangleMesh far_green = square(3.f, {0, 255, 0});
  // Camera at the origin looking along +z: the head-on square is almost fully lit (the
  // headlight points at each triangle's centroid, slightly off its normal: shade ≈ 0.98).
  const core::RigidTransform cam = lookAtCamera({0, 0, 0}, {0, 0, 1}, {0, -1, 0});
  const core::ColorImage img = renderMeshes({&far_green, &near_red}, camera(), cam);
  EXPECT_GT(img(32, 24, 0), 240);
  EXPECT_EQ(img(32, 24, 1), 0);
  // The red square spans ±25 px around the centre at z = 2: the corner pixel stays white.
  EXPECT_EQ(img(0, 0, 0), 255);
  EXPECT_EQ(img(0, 0, 1), 255);
  EXPECT_EQ(img(0, 0, 2), 255);
}

// Threads draw rows of their own; a pixel must still see the triangles in mesh order. Random
// triangles in three planes (overlaps within a plane tie: the first drawn wins), all
// across the image: any thread count gives the one-thread image, pixel for pixel.
TEST(MeshRenderer, ImageIsTheSameForAnyThreadCount) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> xy(-1.4f, 1.4f);
  std::vector<core::TriangleMesh> meshes(3);
  for (size_t m = 0; m < meshes.size(); ++m) {
    core::TriangleMesh& mesh = meshes[m];
    for (int t = 0; t < 400; ++t) {
      const float z = 2.f + 0.25f * static_cast<float>(t % 3);
      const Eigen::Vector3f c(xy(rng), xy(rng), z);
      for (int k = 0; k < 3; ++k) {
        mesh.vertices.push_back(c + Eigen::Vector3f(0.3f * xy(rng), 0.3f * xy(rng), 0.f));
        mesh.vertex_colors.push_back({static_cast<uint8_t>(80 * m), static_cast<uint8_t>(t % 256), 200});
      }
      mesh.triangles.push_back({3 * t, 3 * t + 1, 3 * t + 2});
    }
  }
  const std::vector<const core::TriangleMesh*> all{&meshes[0], &meshes[1], &meshes[2]};
  const core::RigidTransform cam = lookAtCamera({0, 0, 0}, {0, 0, 1}, {0, -1, 0});
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const core::ColorImage one = renderMeshes(all, camera(), cam);
  int drawn = 0;
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) drawn += one(u, v, 2) != 255 || one(u, v, 1) != 255;
  EXPECT_GT(drawn, 64 * 48 / 2);
  for (const int t : {2, 3, 5}) {
    omp_set_num_threads(t);
    const core::ColorImage many = renderMeshes(all, camera(), cam);
    int differ = 0;
    for (int v = 0; v < 48; ++v)
      for (int u = 0; u < 64; ++u)
        for (int ch = 0; ch < 3; ++ch) differ += many(u, v, ch) != one(u, v, ch);
    EXPECT_EQ(differ, 0) << t << " threads";
  }
  omp_set_num_threads(threads);
}

TEST(MeshRenderer, OverviewCameraSeesTheWholeBox) {
  const core::TriangleMesh m = square(0.f, {0, 0, 255});
  const auto [lo, hi] = meshBounds({&m});
  const core::RigidTransform cam = overviewCamera(lo, hi, {0, 0, 1}, camera());
  const core::RigidTransform T_cw = cam.inverse();
  for (const auto& v : m.vertices) {
    const Eigen::Vector3d p = T_cw * v.cast<double>();
    ASSERT_GT(p.z(), 0);
    const Eigen::Vector2d uv = camera().project(p);
    EXPECT_GE(uv.x(), 0);
    EXPECT_LE(uv.x(), 63);
    EXPECT_GE(uv.y(), 0);
    EXPECT_LE(uv.y(), 47);
  }
  EXPECT_THROW(lookAtCamera({0, 0, 0}, {0, 0, 1}, {0, 0, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace semfuse::viz
