#include "sim/trajectory.h"

#include "sim/mesh_scene.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace semfuse::sim {
namespace {

using Vec3 = Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

// Attempt budgets: a room whose free space cannot hold a loop after this many draws is
// reported rather than looped on forever.
constexpr int kMaxPathAttempts = 200;
constexpr int kMaxTargetAttempts = 20;
constexpr int kMaxPointDraws = 400;
constexpr int kSplineSamplesPerSegment = 48;

// Walking speed that bounds the loop length (handheld scanning is ~0.3–0.6 m/s) and the
// view limits that keep the look-at frame well defined and the images informative.
constexpr double kMaxSpeedMps = 0.5;
constexpr double kMinLoopLengthM = 3.0;
constexpr double kDeg = kPi / 180;
constexpr double kPitchLimitRad = 80 * kDeg;  // the look-at frame degenerates near the vertical
constexpr double kMinTargetDistanceM = 0.6;  // horizontal, so that the heading is defined
constexpr double kMaxTurnRadPer100Poses = 0.35;

// Own uniform helpers on the raw engine: std::uniform_*_distribution differ between standard
// libraries, and trajectories must be reproducible from the seed everywhere.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * uniform01(rng);
}
int uniformInt(std::mt19937_64& rng, int n) {  // in [0, n)
  return std::min(n - 1, static_cast<int>(uniform01(rng) * n));
}

/// Euclidean distance from p to a solid (0 inside): exact for yawed boxes and upright
/// cylinders, so thin parts (table legs, shelf boards) cannot slip between sample rays.
double distanceToSolid(const Solid& s, const Vec3& p) {
  const Vec3 d = p - s.centre.cast<double>();
  const Vec3 h = s.half_extent.cast<double>();
  const double dz = std::max(std::abs(d.z()) - h.z(), 0.0);
  if (s.shape == Solid::Shape::kCylinder) {
    const double dr = std::max(std::hypot(d.x(), d.y()) - h.x(), 0.0);
    return std::hypot(dr, dz);
  }
  const double c = std::cos(s.yaw_rad), sn = std::sin(s.yaw_rad);
  const double lx = c * d.x() + sn * d.y(), ly = -sn * d.x() + c * d.y();  // into the box frame
  const double dx = std::max(std::abs(lx) - h.x(), 0.0), dy = std::max(std::abs(ly) - h.y(), 0.0);
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

/// The 26 directions of a 3×3×3 neighbourhood, normalised.
std::array<Eigen::Vector3f, 26> probeDirections() {
  std::array<Eigen::Vector3f, 26> dirs;
  int n = 0;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z)
        if (x || y || z) dirs[n++] = Eigen::Vector3f(x, y, z).normalized();
  return dirs;
}

class FreeSpace {
 public:
  FreeSpace(const Scene& scene, const Renderer& renderer)
      : scene_(scene), renderer_(renderer), dirs_(probeDirections()) {}

  /// True when p is in the room's air, inside no solid and at least `clearance` from every
  /// solid and every mesh triangle (probed by rays) and from the room's boundary (so that the
  /// camera does not leave through a door or window opening).
  bool isFree(const Vec3& p, double clearance) const {
    const Eigen::Vector3f pf = p.cast<float>();
    if (!p.allFinite() || !scene_.inAir(pf)) return false;
    for (const Solid& s : scene_.solids)
      if (s.contains(pf) || distanceToSolid(s, p) < clearance) return false;
    if (!scene_.objects.empty() && enclosingObject(scene_, renderer_, pf) >= 0) return false;
    const auto c = static_cast<float>(clearance);
    for (const Eigen::Vector3f& d : dirs_) {
      if (!scene_.inAir(pf + c * d)) return false;
      if (c > 0 && renderer_.castRay(pf, d, c, nullptr)) return false;
    }
    return true;
  }

 private:
  const Scene& scene_;
  const Renderer& renderer_;
  std::array<Eigen::Vector3f, 26> dirs_;
};

/// A closed centripetal Catmull–Rom spline (Barry–Goldman form): no cusps or self-loops within
/// a segment, unlike the uniform one, when control points are unevenly spaced.
class ClosedSpline {
 public:
  explicit ClosedSpline(std::vector<Vec3> points, double alpha)
      : p_(std::move(points)), alpha_(alpha) {}

  int segments() const { return static_cast<int>(p_.size()); }

  /// Point on segment i (from control point i to i+1, cyclic) at local parameter t in [0, 1].
  Vec3 eval(int i, double t) const {
    const int n = segments();
    const Vec3& p0 = p_[(i - 1 + n) % n];
    const Vec3& p1 = p_[i % n];
    const Vec3& p2 = p_[(i + 1) % n];
    const Vec3& p3 = p_[(i + 2) % n];
    auto knot = [&](const Vec3& a, const Vec3& b) {
      return std::max(std::pow((b - a).norm(), alpha_), 1e-6);
    };
    const double t0 = 0, t1 = t0 + knot(p0, p1), t2 = t1 + knot(p1, p2), t3 = t2 + knot(p2, p3);
    const double s = t1 + t * (t2 - t1);
    const Vec3 a1 = (t1 - s) / (t1 - t0) * p0 + (s - t0) / (t1 - t0) * p1;
    const Vec3 a2 = (t2 - s) / (t2 - t1) * p1 + (s - t1) / (t2 - t1) * p2;
    const Vec3 a3 = (t3 - s) / (t3 - t2) * p2 + (s - t2) / (t3 - t2) * p3;
    const Vec3 b1 = (t2 - s) / (t2 - t0) * a1 + (s - t0) / (t2 - t0) * a2;
    const Vec3 b2 = (t3 - s) / (t3 - t1) * a2 + (s - t1) / (t3 - t1) * a3;
    return (t2 - s) / (t2 - t1) * b1 + (s - t1) / (t2 - t1) * b2;
  }

 private:
  std::vector<Vec3> p_;
  double alpha_;
};

/// Where a position on the loop lies: segment and local parameter.
struct LoopParam {
  int segment;
  double t;
};

/// Dense samples of the loop with cumulative arc length, to place poses evenly by arc length
/// and to check the path between poses for collisions.
struct DenseLoop {
  std::vector<Vec3> points;    // points[k] at parameter k / kSplineSamplesPerSegment
  std::vector<double> length;  // cumulative, length[0] = 0, one more entry than points

  explicit DenseLoop(const ClosedSpline& spline) {
    const int m = kSplineSamplesPerSegment;
    for (int i = 0; i < spline.segments(); ++i)
      for (int k = 0; k < m; ++k) points.push_back(spline.eval(i, static_cast<double>(k) / m));
    length.push_back(0);
    for (size_t k = 0; k < points.size(); ++k)
      length.push_back(length.back() + (points[(k + 1) % points.size()] - points[k]).norm());
  }
  double total() const { return length.back(); }

  /// Inverse of the arc length, linear between dense samples.
  LoopParam at(double s) const {
    const double L = total();
    s = std::fmod(std::max(s, 0.0), L);
    const size_t k = std::min<size_t>(
        std::upper_bound(length.begin(), length.end(), s) - length.begin() - 1, points.size() - 1);
    const double seg = length[k + 1] - length[k];
    const double f = seg > 0 ? (s - length[k]) / seg : 0;
    const double global = (static_cast<double>(k) + f) / kSplineSamplesPerSegment;
    const int segment = std::min(static_cast<int>(global), static_cast<int>(points.size()) - 1);
    return {segment, global - segment};
  }
};

/// Camera-to-world rotation looking along `forward` with world z up: x right, y down, z forward.
Eigen::Matrix3d lookRotation(const Vec3& forward) {
  const Vec3 z = forward.normalized();
  const Vec3 x = z.cross(Vec3::UnitZ()).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

double rotationAngle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = ((a.transpose() * b).trace() - 1) / 2;
  return std::acos(std::clamp(c, -1.0, 1.0));
}

std::string describe(const TrajectoryOptions& o) {
  std::ostringstream s;
  s << o.num_poses << " poses at heights " << o.min_height_m << "–" << o.max_height_m
    << " m with clearance " << o.min_clearance_m << " m";
  return s.str();
}

void validate(const TrajectoryOptions& o) {
  const std::string what = "generateTrajectory: ";
  if (o.num_poses < 1) throw std::invalid_argument(what + "num_poses must be positive");
  if (!(std::isfinite(o.min_height_m) && std::isfinite(o.max_height_m) &&
        o.min_height_m <= o.max_height_m))
    throw std::invalid_argument(what + "need finite min_height_m <= max_height_m");
  if (!(std::isfinite(o.min_clearance_m) && o.min_clearance_m >= 0))
    throw std::invalid_argument(what + "min_clearance_m must be finite and >= 0");
  if (!(std::isfinite(o.duration_s) && o.duration_s > 0))
    throw std::invalid_argument(what + "duration_s must be positive");
  if (!(std::isfinite(o.min_pitch_deg) && std::isfinite(o.max_pitch_deg) && o.min_pitch_deg <= o.max_pitch_deg &&
        o.min_pitch_deg >= -80 && o.max_pitch_deg <= 80))
    throw std::invalid_argument(what + "the pitch range must satisfy -80 <= min <= max <= 80 degrees");
}

/// A point of the footprint drawn uniformly by area, at a height in [z0, z1].
Vec3 drawInFootprint(const Scene& scene, std::mt19937_64& rng, double z0, double z1) {
  double total = 0;
  for (const auto& r : scene.footprint) total += std::max(0.f, (r[2] - r[0]) * (r[3] - r[1]));
  double pick = uniform01(rng) * total;
  const Eigen::Vector4f* chosen = &scene.footprint.back();
  for (const auto& r : scene.footprint) {
    pick -= std::max(0.f, (r[2] - r[0]) * (r[3] - r[1]));
    if (pick <= 0) {
      chosen = &r;
      break;
    }
  }
  const auto& r = *chosen;
  return {uniform(rng, r[0], r[2]), uniform(rng, r[1], r[3]), uniform(rng, z0, z1)};
}

}  // namespace

std::vector<core::RigidTransform> generateTrajectory(const Scene& scene, const Renderer& renderer,
                                                     uint64_t seed,
                                                     const TrajectoryOptions& options) {
  validate(options);
  if (scene.footprint.empty())
    throw std::invalid_argument("generateTrajectory: the scene has no footprint (no air)");
  std::mt19937_64 rng(seed);
  const FreeSpace free_space(scene, renderer);
  const double clearance = options.min_clearance_m;
  // Waypoints keep away from the height limits and from geometry with a margin, because the
  // spline between them bulges out a little.
  const double h_margin = 0.1 * (options.max_height_m - options.min_height_m);
  const double floor_z = scene.floor_z_m;
  const double wz0 = floor_z + options.min_height_m + h_margin;
  const double wz1 = floor_z + options.max_height_m - h_margin;
  const double waypoint_clearance = clearance + 0.1;
  const double max_length = std::max(kMinLoopLengthM, kMaxSpeedMps * options.duration_s);
  const double max_turn =
      kMaxTurnRadPer100Poses * std::max(1.0, 100.0 / static_cast<double>(options.num_poses));
  const double min_pitch = std::max(-kPitchLimitRad, (options.min_pitch_deg - 20) * kDeg);
  const double max_pitch = std::min(kPitchLimitRad, (options.max_pitch_deg + 10) * kDeg);

  std::vector<Vec3> furniture;  // look-at candidates on furniture
  for (const Solid& s : scene.solids)
    if (!s.structure) furniture.push_back(s.centre.cast<double>());
  for (const MeshObject& o : scene.objects)
    if (!o.structure) furniture.push_back(o.centroid.cast<double>());

  for (int attempt = 0; attempt < kMaxPathAttempts; ++attempt) {
    // 1. A loop centre in free space and waypoints around it, in angular order, so that the
    //    polygon is star-shaped (no crossings) and the camera circles the centre once.
    Vec3 centre;
    bool found = false;
    for (int i = 0; i < kMaxPointDraws && !found; ++i) {
      centre = drawInFootprint(scene, rng, wz0, wz1);
      found = free_space.isFree(centre, waypoint_clearance + 0.2);
    }
    if (!found) break;  // no free space at all: report below
    const int n = 5 + uniformInt(rng, 3);
    const double radius = max_length / (2 * kPi) * 1.1;
    std::vector<Vec3> waypoints;
    const double phase = uniform(rng, 0, 2 * kPi);
    for (int k = 0; k < n; ++k) {
      bool ok = false;
      for (int i = 0; i < 30 && !ok; ++i) {
        const double phi = phase + 2 * kPi * (k + uniform(rng, -0.3, 0.3)) / n;
        // Shrink towards the centre on repeated failure: near walls and tall furniture the
        // circle is squeezed.
        const double r = radius * uniform(rng, 0.5, 1.0) * (1.0 - i / 40.0);
        const Vec3 w = centre + Vec3(r * std::cos(phi), r * std::sin(phi), 0) +
                       Vec3(0, 0, uniform(rng, wz0, wz1) - centre.z());
        if (free_space.isFree(w, waypoint_clearance)) {
          waypoints.push_back(w);
          ok = true;
        }
      }
      if (!ok) break;
    }
    if (static_cast<int>(waypoints.size()) < n) continue;

    // 2. The closed spline, sampled densely; every dense sample must be free (samples are a
    //    few centimetres apart, hence the half-spacing margin) and within the height range.
    const ClosedSpline path(waypoints, /*alpha=*/0.5);
    const DenseLoop dense(path);
    if (dense.total() > max_length * 1.5) continue;
    const double spacing = dense.total() / static_cast<double>(dense.points.size());
    bool path_ok = true;
    for (const Vec3& p : dense.points) {
      if (p.z() < floor_z + options.min_height_m || p.z() > floor_z + options.max_height_m ||
          !free_space.isFree(p, clearance + 0.5 * spacing)) {
        path_ok = false;
        break;
      }
    }
    if (!path_ok) continue;

    // 3. Poses evenly by arc length.
    std::vector<LoopParam> params;
    std::vector<Vec3> positions;
    for (int i = 0; i < options.num_poses; ++i) {
      params.push_back(dense.at(dense.total() * i / options.num_poses));
      positions.push_back(path.eval(params.back().segment, params.back().t));
      if (!free_space.isFree(positions.back(), clearance)) path_ok = false;
    }
    if (!path_ok) continue;

    // 4. Look-at targets, one per waypoint, across the loop's centre (so the camera pans once
    //    around the room over the loop), on furniture or on whatever surface a ray in that
    //    direction hits first (walls, mostly); a second closed spline interpolates them.
    for (int target_attempt = 0; target_attempt < kMaxTargetAttempts; ++target_attempt) {
      std::vector<Vec3> targets;
      for (const Vec3& w : waypoints) {
        const Vec3 across = centre - w;
        const double heading = std::atan2(across.y(), across.x()) + uniform(rng, -0.5, 0.5);
        std::vector<const Vec3*> candidates;
        for (const Vec3& f : furniture) {
          const Vec3 d = f - w;
          const double h = std::hypot(d.x(), d.y());
          if (h < 1.0) continue;
          const double diff = std::remainder(std::atan2(d.y(), d.x()) - heading, 2 * kPi);
          if (std::abs(diff) < 0.6) candidates.push_back(&f);
        }
        if (!candidates.empty() && uniform01(rng) < 0.6) {
          targets.push_back(*candidates[uniformInt(rng, static_cast<int>(candidates.size()))]);
          continue;
        }
        const double pitch = uniform(rng, options.min_pitch_deg * kDeg, options.max_pitch_deg * kDeg);
        const Vec3 dir(std::cos(heading) * std::cos(pitch), std::sin(heading) * std::cos(pitch),
                       std::sin(pitch));
        float t = 0;
        const bool hit = renderer.castRay(w.cast<float>(), dir.cast<float>(), 20.f, &t);
        targets.push_back(w + (hit ? std::max<double>(t, 1.0) : 3.0) * dir);
      }
      const ClosedSpline look(targets, /*alpha=*/0.0);  // uniform: targets may coincide

      std::vector<core::RigidTransform> poses;
      bool look_ok = true;
      for (int i = 0; i < options.num_poses && look_ok; ++i) {
        Vec3 d = look.eval(params[i].segment, params[i].t) - positions[i];
        const double h = std::hypot(d.x(), d.y());
        if (h < kMinTargetDistanceM) {
          look_ok = false;
          break;
        }
        // Limit the pitch: the look-at frame degenerates near the vertical, and views straight
        // at the floor or ceiling show little.
        const double pitch = std::clamp(std::atan2(d.z(), h), min_pitch, max_pitch);
        d = Vec3(d.x() / h * std::cos(pitch), d.y() / h * std::cos(pitch), std::sin(pitch));
        const Eigen::Matrix3d R = lookRotation(d);
        if (!poses.empty() && rotationAngle(poses.back().rotation(), R) > max_turn) look_ok = false;
        poses.emplace_back(R, positions[i]);
      }
      if (look_ok && options.num_poses > 1 &&
          rotationAngle(poses.back().rotation(), poses.front().rotation()) > max_turn)
        look_ok = false;  // the loop is closed: the last pose leads back to the first
      if (look_ok) return poses;
    }
  }
  std::ostringstream message;
  message << "generateTrajectory: no collision-free camera loop found for " << describe(options)
          << " in " << kMaxPathAttempts << " attempts (scene seed " << scene.seed
          << ", trajectory seed " << seed << "); the room's free space is too small";
  throw std::runtime_error(message.str());
}

}  // namespace semfuse::sim
