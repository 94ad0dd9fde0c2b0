#pragma once
/// @file Ray casting of a Scene (Embree 3) into depth, label, normal and intensity images.

#include "core/camera.h"
#include "core/image.h"
#include "core/pose.h"
#include "sim/scene.h"

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace semfuse::sim {

/// What one camera sees. Images are empty unless requested.
struct RenderedView {
  core::DepthImage depth_m;        ///< z-depth along the optical axis; 0 where no hit
  core::LabelImage labels;         ///< class of the hit triangle; kNoLabel where no hit
  core::Image<float> normals;      ///< 3 channels, unit normal in the camera frame, facing the camera
  core::Image<float> intensity;    ///< shaded reflectance in [0, 1] (headlight + ambient)
  core::Image<uint16_t> material;  ///< material index; 0xFFFF where no hit
  core::Image<float> incidence_rad;  ///< angle between the reversed ray and the normal, [0, π/2]
};

struct RenderRequest {
  bool labels = true, normals = true, intensity = true, material = true;
  bool incidence = true;  ///< incidence_rad; depth is always rendered
};

/// Owns an Embree device and the scene's BVH; render() is const and thread-safe.
class Renderer {
 public:
  explicit Renderer(const Scene& scene);  ///< the scene must outlive the renderer
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// One ray through every pixel centre (u, v integers). Parallel over rows.
  RenderedView render(const core::PinholeIntrinsics& K, const core::RigidTransform& T_world_camera,
                      const RenderRequest& request = {}) const;

  /// Rectified stereo pair: the left camera is T_world_left, the right one is displaced by
  /// `baseline_m` along the left camera's x axis with the same intrinsics. Returns the shaded
  /// intensities of both (the left view's other channels as render()).
  std::pair<RenderedView, RenderedView> renderStereo(const core::PinholeIntrinsics& K,
                                                     const core::RigidTransform& T_world_left,
                                                     double baseline_m) const;

  /// First hit along a world ray (t in units of |dir|); false when nothing is hit within t_max.
  bool castRay(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_max,
               float* t_hit) const;

  /// Every hit along a world ray within t_max as (t, triangle index), nearest first; hits of
  /// one surface closer than 1e-6·|dir|·max(1, t) to the previous one are not reported twice.
  std::vector<std::pair<float, uint32_t>> castRayAll(const Eigen::Vector3f& origin,
                                                     const Eigen::Vector3f& dir, float t_max) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace semfuse::sim
