#include "sim/ground_truth.h"

#include "sim/internal/label_vote.h"
#include "sim/internal/mesh_ground_truth.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace semfuse::sim {

namespace {

struct Aabb {
  Eigen::Vector3f lo, hi;
};

Aabb solidBounds(const Solid& s) {
  Eigen::Vector3f h = s.half_extent;
  if (s.shape == Solid::Shape::kBox) {
    const float c = std::abs(std::cos(s.yaw_rad)), sn = std::abs(std::sin(s.yaw_rad));
    h = {c * s.half_extent.x() + sn * s.half_extent.y(),
         sn * s.half_extent.x() + c * s.half_extent.y(), s.half_extent.z()};
  }
  return {s.centre - h, s.centre + h};
}

/// Labels points of a scene. Solids are binned on a 2D grid over the volume's footprint so
/// that a point tests only the few solids near it, in scene order (the first solid wins).
class SceneLabeller {
 public:
  SceneLabeller(const Scene& scene, const core::Grid& grid, double structure_depth_m)
      : scene_(scene),
        structure_depth_m_(float(structure_depth_m)),
        free_label_(uint8_t(scene.classes.size())) {
    for (const Solid& s : scene.solids) bounds_.push_back(solidBounds(s));
    const Eigen::Vector3d lo = grid.minCorner(), hi = grid.maxCorner();
    bin_origin_ = lo.head<2>().cast<float>();
    bins_x_ = std::max(1, int(std::ceil((hi.x() - lo.x()) / kBinSizeM)));
    bins_y_ = std::max(1, int(std::ceil((hi.y() - lo.y()) / kBinSizeM)));
    bins_.resize(size_t(bins_x_) * bins_y_);
    // Samples lie within half a voxel of the voxel centre whose bin is looked up.
    const float pad = float(0.5 * grid.voxel_size_m) + 1e-4f;
    for (size_t i = 0; i < bounds_.size(); ++i) {
      const int x0 = binX(bounds_[i].lo.x() - pad), x1 = binX(bounds_[i].hi.x() + pad);
      const int y0 = binY(bounds_[i].lo.y() - pad), y1 = binY(bounds_[i].hi.y() + pad);
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) bins_[size_t(y) * bins_x_ + x].push_back(int(i));
      }
    }
  }

  /// Solids that may contain points within half a voxel of `centre`, in scene order.
  const std::vector<int>& candidates(const Eigen::Vector3f& centre) const {
    return bins_[size_t(binY(centre.y())) * bins_x_ + binX(centre.x())];
  }

  uint8_t label(const Eigen::Vector3f& p, const std::vector<int>& candidates) const {
    for (int i : candidates) {
      const Aabb& b = bounds_[i];
      if ((p.array() < b.lo.array()).any() || (p.array() > b.hi.array()).any()) continue;
      const Solid& s = scene_.solids[i];
      if (!s.contains(p)) continue;
      if (s.structure && distanceToAir(p) > structure_depth_m_) return core::kUnknownLabel;
      return uint8_t(s.label);
    }
    return scene_.inAir(p) ? free_label_ : core::kUnknownLabel;
  }

  /// Could the cube [lo, hi] hold more than one label? Conservative: true whenever a solid's
  /// bounds cut the cube without the solid containing it entirely, or the air's boundary
  /// crosses it.
  bool mixed(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi,
             const std::vector<int>& candidates) const {
    for (int i : candidates) {
      const Aabb& b = bounds_[i];
      if (!((b.lo.array() < hi.array()).all() && (b.hi.array() > lo.array()).all())) continue;
      int inside = 0;
      for (int c = 0; c < 8; ++c) inside += scene_.solids[i].contains(corner(lo, hi, c));
      if (inside < 8) return true;
      // Solids are convex: the cube lies inside this one, which wins over later ones.
      return false;
    }
    int in_air = 0;
    for (int c = 0; c < 8; ++c) in_air += scene_.inAir(corner(lo, hi, c));
    return in_air != 0 && in_air != 8;
  }

  uint8_t freeLabel() const { return free_label_; }

 private:
  static constexpr double kBinSizeM = 0.25;

  static Eigen::Vector3f corner(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, int c) {
    return {(c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(), (c & 4) ? hi.z() : lo.z()};
  }
  int binX(float x) const {
    return std::clamp(int(std::floor((x - bin_origin_.x()) / kBinSizeM)), 0, bins_x_ - 1);
  }
  int binY(float y) const {
    return std::clamp(int(std::floor((y - bin_origin_.y()) / kBinSizeM)), 0, bins_y_ - 1);
  }

  /// Euclidean distance to the room's air, the union of the footprint boxes × [0, height].
  float distanceToAir(const Eigen::Vector3f& p) const {
    const float dz = std::max({scene_.floor_z_m - p.z(), 0.0f, p.z() - scene_.floor_z_m - scene_.height_m});
    float best = std::numeric_limits<float>::max();
    for (const Eigen::Vector4f& r : scene_.footprint) {
      const float dx = std::max({r[0] - p.x(), 0.0f, p.x() - r[2]});
      const float dy = std::max({r[1] - p.y(), 0.0f, p.y() - r[3]});
      best = std::min(best, dx * dx + dy * dy + dz * dz);
    }
    return std::sqrt(best);
  }

  const Scene& scene_;
  float structure_depth_m_;
  uint8_t free_label_;
  std::vector<Aabb> bounds_;
  Eigen::Vector2f bin_origin_;
  int bins_x_ = 1, bins_y_ = 1;
  std::vector<std::vector<int>> bins_;
};

}  // namespace

core::LabelVolume sceneGroundTruth(const Scene& scene, const core::Grid& grid, int supersample,
                                   double structure_depth_m) {
  grid.validate("sceneGroundTruth");
  if (supersample < 1) {
    throw std::invalid_argument("sceneGroundTruth: supersample must be >= 1, got " +
                                std::to_string(supersample));
  }
  if (!(structure_depth_m >= 0)) {
    throw std::invalid_argument("sceneGroundTruth: structure_depth_m must be >= 0");
  }
  if (scene.classes.size() >= core::kUnknownLabel) {
    throw std::invalid_argument("sceneGroundTruth: too many classes for 8-bit labels");
  }
  if (!scene.objects.empty()) return internal::meshGroundTruth(scene, grid, supersample, structure_depth_m);
  const SceneLabeller labeller(scene, grid, structure_depth_m);
  core::LabelVolume out(grid);
  const int nx = grid.dims.x(), ny = grid.dims.y(), nz = grid.dims.z();
  const float vs = float(grid.voxel_size_m);
  const Eigen::Vector3f half = Eigen::Vector3f::Constant(0.5f * vs);
  const int n = supersample;
  const uint8_t free_label = labeller.freeLabel();
  std::vector<uint8_t> rescue(size_t(grid.numVoxels()), core::kUnknownLabel);
  std::vector<uint16_t> rescue_count(size_t(grid.numVoxels()), 0);

#pragma omp parallel for schedule(dynamic, 4)
  for (int64_t row = 0; row < int64_t(ny) * nz; ++row) {
    const int j = int(row % ny), k = int(row / ny);
    std::array<uint16_t, 256> counts;
    for (int i = 0; i < nx; ++i) {
      const Eigen::Vector3f c = grid.voxelCenter(i, j, k).cast<float>();
      const std::vector<int>& candidates = labeller.candidates(c);
      uint8_t result;
      if (n == 1 || !labeller.mixed(c - half, c + half, candidates)) {
        result = labeller.label(c, candidates);
      } else {
        counts.fill(0);
        for (int a = 0; a < n; ++a) {
          for (int b = 0; b < n; ++b) {
            for (int e = 0; e < n; ++e) {
              const Eigen::Vector3f p =
                  c + vs * Eigen::Vector3f((e + 0.5f) / n - 0.5f, (b + 0.5f) / n - 0.5f,
                                           (a + 0.5f) / n - 0.5f);
              ++counts[labeller.label(p, candidates)];
            }
          }
        }
        const internal::VoxelVote vote = internal::voteSamples(counts, n * n * n, free_label);
        result = vote.label;
        rescue[size_t(grid.index(i, j, k))] = vote.rescue_class;
        rescue_count[size_t(grid.index(i, j, k))] = vote.rescue_count;
      }
      out.labels[size_t(grid.index(i, j, k))] = result;
    }
  }
  internal::rescueThinParts(grid, rescue, rescue_count, out.labels);
  return out;
}

}  // namespace semfuse::sim
