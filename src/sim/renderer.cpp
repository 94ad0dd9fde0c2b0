#include "sim/renderer.h"

#include <embree3/rtcore.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <string>

#include "core/frame.h"

namespace semfuse::sim {
namespace {

constexpr uint16_t kNoMaterial = 0xFFFF;

// Headlight shading (the light sits at the camera): ambient + Lambert, plus a white highlight on
// glossy surfaces so that stereo sees their view-dependent appearance.
constexpr float kAmbient = 0.15f;
constexpr float kDiffuse = 0.85f;
constexpr float kSpecular = 0.6f;
constexpr int kSpecularExponent = 40;

const char* errorName(RTCError code) {
  switch (code) {
    case RTC_ERROR_NONE:
      return "no error";
    case RTC_ERROR_UNKNOWN:
      return "unknown error";
    case RTC_ERROR_INVALID_ARGUMENT:
      return "invalid argument";
    case RTC_ERROR_INVALID_OPERATION:
      return "invalid operation";
    case RTC_ERROR_OUT_OF_MEMORY:
      return "out of memory";
    case RTC_ERROR_UNSUPPORTED_CPU:
      return "unsupported CPU";
    case RTC_ERROR_CANCELLED:
      return "cancelled";
  }
  return "unrecognised error";
}

float powInt(float x, int n) {
  float r = 1.f;
  for (; n > 0; n >>= 1, x *= x)
    if (n & 1) r *= x;
  return r;
}

}  // namespace

struct Renderer::Impl {
  const Scene* scene = nullptr;
  RTCDevice device = nullptr;
  RTCScene rtc_scene = nullptr;
  std::mutex error_mutex;
  std::string error_message;  // from Embree's error callback, which carries the text

  ~Impl() {
    if (rtc_scene) rtcReleaseScene(rtc_scene);
    if (device) rtcReleaseDevice(device);
  }

  static void onError(void* user, RTCError code, const char* message) {
    auto* self = static_cast<Impl*>(user);
    std::lock_guard<std::mutex> lock(self->error_mutex);
    if (self->error_message.empty())
      self->error_message =
          std::string(errorName(code)) + (message ? ": " : "") + (message ? message : "");
  }

  /// Throws std::runtime_error with Embree's message when the device recorded an error.
  void check(const char* during) {
    const RTCError code = rtcGetDeviceError(device);
    if (code == RTC_ERROR_NONE) return;
    std::string message;
    {
      std::lock_guard<std::mutex> lock(error_mutex);
      message = error_message.empty() ? errorName(code) : error_message;
      error_message.clear();
    }
    throw std::runtime_error(std::string("Renderer: Embree failed during ") + during + ": " +
                             message);
  }

  /// Shading and label lookups of one hit of triangle `prim` at distance `t` with Embree's
  /// unnormalised geometric normal `ng`; `dir` is the world ray (unit camera z).
  void shade(unsigned prim, float t, const Eigen::Vector3f& ng, const Eigen::Matrix3f& R_cw,
             const RenderRequest& request, const Eigen::Vector3f& origin,
             const Eigen::Vector3f& dir, RenderedView& view, int u, int v) const;
};

Renderer::Renderer(const Scene& scene) : impl_(std::make_unique<Impl>()) {
  const auto& mesh = scene.mesh;
  const size_t num_tri = mesh.triangles.size();
  if (scene.triangle_label.size() != num_tri || scene.triangle_material.size() != num_tri)
    throw std::invalid_argument("Renderer: the scene has " + std::to_string(num_tri) +
                                " triangles but " + std::to_string(scene.triangle_label.size()) +
                                " labels and " + std::to_string(scene.triangle_material.size()) +
                                " materials");
  for (size_t i = 0; i < num_tri; ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    if (t.minCoeff() < 0 || t.maxCoeff() >= static_cast<int>(mesh.vertices.size()))
      throw std::invalid_argument("Renderer: triangle " + std::to_string(i) +
                                  " indexes a vertex out of range");
    if (scene.triangle_material[i] >= scene.materials.size())
      throw std::invalid_argument("Renderer: triangle " + std::to_string(i) + " has material " +
                                  std::to_string(scene.triangle_material[i]) + " of " +
                                  std::to_string(scene.materials.size()));
  }
  impl_->scene = &scene;

  // One build thread: Embree's parallel builders may produce different (equally valid) trees
  // per run, and the tree decides which of two triangles wins an exact tie (shared edges of
  // differently labelled faces). A single-threaded build of a room (~10k triangles) takes a
  // few milliseconds; rays are traced from our own OpenMP threads regardless.
  impl_->device = rtcNewDevice("threads=1");
  if (!impl_->device)
    throw std::runtime_error(std::string("Renderer: cannot create the Embree device: ") +
                             errorName(rtcGetDeviceError(nullptr)));
  rtcSetDeviceErrorFunction(impl_->device, &Impl::onError, impl_.get());

  impl_->rtc_scene = rtcNewScene(impl_->device);
  impl_->check("rtcNewScene");
  // Robust traversal: rays through shared edges and vertices (frequent for axis-aligned
  // cameras looking at boxes) must not slip between triangles.
  rtcSetSceneFlags(impl_->rtc_scene, RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(impl_->rtc_scene, RTC_BUILD_QUALITY_HIGH);

  if (num_tri > 0) {
    RTCGeometry geom = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    impl_->check("rtcNewGeometry");
    // Embree-allocated buffers carry the padding its SIMD loads need past the last vertex.
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                3 * sizeof(float), mesh.vertices.size()));
    auto* indices = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), num_tri));
    if (!vertices || !indices) {
      rtcReleaseGeometry(geom);
      impl_->check("rtcSetNewGeometryBuffer");
      throw std::runtime_error("Renderer: Embree returned no geometry buffer");
    }
    for (size_t i = 0; i < mesh.vertices.size(); ++i)
      for (int a = 0; a < 3; ++a) vertices[3 * i + a] = mesh.vertices[i][a];
    for (size_t i = 0; i < num_tri; ++i)
      for (int a = 0; a < 3; ++a) indices[3 * i + a] = static_cast<unsigned>(mesh.triangles[i][a]);
    rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(impl_->rtc_scene, geom);  // geometry id 0
    rtcReleaseGeometry(geom);
    impl_->check("geometry setup");
  }
  rtcCommitScene(impl_->rtc_scene);
  impl_->check("rtcCommitScene");
}

Renderer::~Renderer() = default;

void Renderer::Impl::shade(unsigned prim, float t, const Eigen::Vector3f& ng,
                           const Eigen::Matrix3f& R_cw, const RenderRequest& request,
                           const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                           RenderedView& view, int u, int v) const {
  if (request.labels) view.labels(u, v) = scene->triangle_label[prim];
  if (request.material) view.material(u, v) = scene->triangle_material[prim];
  if (!request.normals && !request.intensity && !request.incidence) return;

  // Geometric normal, oriented against the ray so that it faces the camera.
  Eigen::Vector3f n = ng;
  const float n_norm = n.norm();
  n = n_norm > 0 ? Eigen::Vector3f(n / n_norm) : Eigen::Vector3f(-dir.normalized());
  if (n.dot(dir) > 0) n = -n;
  const float cos_inc = std::clamp(-n.dot(dir) / dir.norm(), 0.f, 1.f);
  if (request.normals) {
    const Eigen::Vector3f n_cam = R_cw * n;
    for (int c = 0; c < 3; ++c) view.normals(u, v, c) = n_cam[c];
  }
  if (request.incidence) view.incidence_rad(u, v) = std::acos(cos_inc);
  if (request.intensity) {
    const Material& material = scene->materials[scene->triangle_material[prim]];
    const Eigen::Vector3f p = origin + t * dir;
    float value = material.reflectance(p) * (kAmbient + kDiffuse * cos_inc);
    if (material.specular) value += kSpecular * powInt(cos_inc, kSpecularExponent);
    view.intensity(u, v) = std::clamp(value, 0.f, 1.f);
  }
}

RenderedView Renderer::render(const core::PinholeIntrinsics& K,
                              const core::RigidTransform& T_world_camera,
                              const RenderRequest& request) const {
  K.validate("Renderer::render");
  const int W = K.width, H = K.height;
  RenderedView view;
  view.depth_m = core::DepthImage(W, H, 1, 0.f);
  if (request.labels) view.labels = core::LabelImage(W, H, 1, core::kNoLabel);
  if (request.normals) view.normals = core::Image<float>(W, H, 3, 0.f);
  if (request.intensity) view.intensity = core::Image<float>(W, H, 1, 0.f);
  if (request.material) view.material = core::Image<uint16_t>(W, H, 1, kNoMaterial);
  if (request.incidence) view.incidence_rad = core::Image<float>(W, H, 1, 0.f);

  const Eigen::Matrix3d& R = T_world_camera.rotation();
  const Eigen::Matrix3f R_wc = R.cast<float>();
  const Eigen::Matrix3f R_cw = R_wc.transpose();
  const Eigen::Vector3f origin = T_world_camera.translation().cast<float>();
  const Impl& impl = *impl_;

  // Coherent primary rays are traced as 4×4 packets (rtcIntersect16), about twice as fast as
  // single rays. Every pixel's result depends on its own ray only (a packet is a SIMD batch of
  // independent rays), so the images do not depend on the thread count or the schedule.
  constexpr int kTile = 4;
  const int tiles_x = (W + kTile - 1) / kTile, tiles_y = (H + kTile - 1) / kTile;
#pragma omp parallel
  {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    alignas(64) RTCRayHit16 packet;
    alignas(64) int valid[16];
    Eigen::Vector3f dirs[16];
#pragma omp for schedule(dynamic, 1)
    for (int ty = 0; ty < tiles_y; ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        for (int i = 0; i < 16; ++i) {
          const int u = tx * kTile + i % kTile, v = ty * kTile + i / kTile;
          valid[i] = u < W && v < H ? -1 : 0;
          // Direction with unit camera z: the hit distance t is the z-depth itself.
          dirs[i] = (R * K.unproject(std::min(u, W - 1), std::min(v, H - 1), 1.0)).cast<float>();
          packet.ray.org_x[i] = origin.x();
          packet.ray.org_y[i] = origin.y();
          packet.ray.org_z[i] = origin.z();
          packet.ray.dir_x[i] = dirs[i].x();
          packet.ray.dir_y[i] = dirs[i].y();
          packet.ray.dir_z[i] = dirs[i].z();
          packet.ray.tnear[i] = 0.f;
          packet.ray.tfar[i] = std::numeric_limits<float>::infinity();
          packet.ray.time[i] = 0.f;
          packet.ray.mask[i] = 0xFFFFFFFFu;
          packet.ray.id[i] = i;
          packet.ray.flags[i] = 0;
          packet.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
          packet.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
        }
        rtcIntersect16(valid, impl.rtc_scene, &context, &packet);
        for (int i = 0; i < 16; ++i) {
          if (!valid[i] || packet.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
          const int u = tx * kTile + i % kTile, v = ty * kTile + i / kTile;
          const float t = packet.ray.tfar[i];
          view.depth_m(u, v) = t;
          const Eigen::Vector3f ng(packet.hit.Ng_x[i], packet.hit.Ng_y[i], packet.hit.Ng_z[i]);
          impl.shade(packet.hit.primID[i], t, ng, R_cw, request, origin, dirs[i], view, u, v);
        }
      }
    }
  }
  return view;
}

std::pair<RenderedView, RenderedView> Renderer::renderStereo(
    const core::PinholeIntrinsics& K, const core::RigidTransform& T_world_left,
    double baseline_m) const {
  if (!std::isfinite(baseline_m))
    throw std::invalid_argument("Renderer::renderStereo: baseline is not finite");
  const core::RigidTransform T_left_right(Eigen::Matrix3d::Identity(),
                                          Eigen::Vector3d(baseline_m, 0, 0));
  RenderRequest right_request;
  right_request.labels = right_request.normals = right_request.material = false;
  right_request.incidence = false;
  right_request.intensity = true;
  RenderedView left = render(K, T_world_left);
  RenderedView right = render(K, T_world_left * T_left_right, right_request);
  return {std::move(left), std::move(right)};
}

namespace {

RTCRayHit makeRay(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_near, float t_max) {
  RTCRayHit rh;
  rh.ray.org_x = origin.x();
  rh.ray.org_y = origin.y();
  rh.ray.org_z = origin.z();
  rh.ray.dir_x = dir.x();
  rh.ray.dir_y = dir.y();
  rh.ray.dir_z = dir.z();
  rh.ray.tnear = t_near;
  rh.ray.tfar = t_max;
  rh.ray.time = 0.f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

}  // namespace

bool Renderer::castRay(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float t_max,
                       float* t_hit) const {
  if (!origin.allFinite() || !dir.allFinite() || dir.squaredNorm() == 0 || !(t_max > 0))
    return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh = makeRay(origin, dir, 0.f, t_max);
  rtcIntersect1(impl_->rtc_scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  if (t_hit) *t_hit = rh.ray.tfar;
  return true;
}

std::vector<std::pair<float, uint32_t>> Renderer::castRayAll(const Eigen::Vector3f& origin,
                                                             const Eigen::Vector3f& dir,
                                                             float t_max) const {
  std::vector<std::pair<float, uint32_t>> hits;
  if (!origin.allFinite() || !dir.allFinite() || dir.squaredNorm() == 0 || !(t_max > 0))
    return hits;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  float t_near = 0.f;
  while (t_near < t_max) {
    RTCRayHit rh = makeRay(origin, dir, t_near, t_max);
    rtcIntersect1(impl_->rtc_scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
    hits.emplace_back(rh.ray.tfar, rh.hit.primID);
    // Restart just past the hit: a neighbouring triangle of the same surface (a shared edge)
    // lies within the step and is skipped, a distinct surface never is at this spacing.
    t_near = rh.ray.tfar + 1e-6f * std::max(1.f, rh.ray.tfar);
  }
  return hits;
}

}  // namespace semfuse::sim
