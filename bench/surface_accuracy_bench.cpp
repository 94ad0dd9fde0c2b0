// Surface accuracy against the truth: semfuse's fused TSDF surface and Open3D's ScalableTSDFVolume
// mesh, from the same frames at equal voxel size and truncation (2 voxels), against the
// simulator's exact scene mesh (`scene.ply` of a `semfuse simulate` scene). Prints, for each
// reconstruction, accuracy (distances of its surface to the truth), completeness (of the
// observed truth to it) and the F-score at 1 and 2 voxels; semfuse with and without free space
// carving the TSDF (IntegratorOptions::carve_free_space). Usage:
//   bench_surface_accuracy SCENE_DIR [--sensor kinect] [--voxel-size 0.02] [--samples 300000]
// "Observed truth": the truth's sample points some frame (every 10th) sees — they project into
// its image where the measured depth is within one voxel of theirs — the same points for all
// methods, so that surfaces no frame saw count for none.
#include "core/timer.h"
#include "fusion/multi_sensor_fuser.h"
#include "io/dataset_reader.h"
#include "pipeline/fused_surface.h"

#include <open3d/Open3D.h>
#include <open3d/t/geometry/RaycastingScene.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace semfuse;

namespace {

std::vector<float> distancesTo(const open3d::geometry::TriangleMesh& mesh, const open3d::geometry::PointCloud& points) {
  open3d::t::geometry::RaycastingScene scene;
  scene.AddTriangles(open3d::t::geometry::TriangleMesh::FromLegacy(mesh));
  std::vector<float> xyz;
  for (const auto& p : points.points_) xyz.insert(xyz.end(), {float(p.x()), float(p.y()), float(p.z())});
  const open3d::core::Tensor query(xyz, {int64_t(points.points_.size()), 3}, open3d::core::Float32);
  const open3d::core::Tensor d = scene.ComputeDistance(query);
  const float* v = d.GetDataPtr<float>();
  return std::vector<float>(v, v + points.points_.size());
}

double fraction(const std::vector<float>& d, double tau, const std::vector<bool>* mask = nullptr) {
  size_t n = 0, hit = 0;
  for (size_t i = 0; i < d.size(); ++i) {
    if (mask && !(*mask)[i]) continue;
    ++n;
    hit += d[i] < tau;
  }
  return n ? double(hit) / n : 0;
}

double median(std::vector<float> v, const std::vector<bool>* mask = nullptr) {
  if (mask) {
    std::vector<float> kept;
    for (size_t i = 0; i < v.size(); ++i)
      if ((*mask)[i]) kept.push_back(v[i]);
    v.swap(kept);
  }
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

open3d::geometry::TriangleMesh toOpen3d(const core::TriangleMesh& m) {
  open3d::geometry::TriangleMesh out;
  for (const auto& v : m.vertices) out.vertices_.emplace_back(v.x(), v.y(), v.z());
  for (const auto& t : m.triangles) out.triangles_.emplace_back(t.x(), t.y(), t.z());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_surface_accuracy SCENE_DIR [--sensor S] [--voxel-size M] [--samples N]\n");
    return 2;
  }
  const std::string dir = argv[1];
  std::string sensor;
  double vs = 0.02;
  int samples = 300000;
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--sensor") sensor = argv[i + 1];
    else if (a == "--voxel-size") vs = std::atof(argv[i + 1]);
    else if (a == "--samples") samples = std::atoi(argv[i + 1]);
  }
  try {
    const core::Dataset ds = io::openDataset(dir);
    const core::SensorStream& stream = sensor.empty() ? ds.sensors.at(0) : ds.sensor(sensor);
    const core::PinholeIntrinsics& K = stream.info().intrinsics;
    auto truth = std::make_shared<open3d::geometry::TriangleMesh>();
    if (!open3d::io::ReadTriangleMesh(dir + "/scene.ply", *truth) || truth->triangles_.empty())
      throw std::runtime_error(dir + "/scene.ply: no truth mesh (a `semfuse simulate` scene is needed)");

    fusion::IntegratorOptions opt;
    opt.band_voxels = 2.0;
    opt.carve_free_space = false;
    fusion::IntegratorOptions carving = opt;
    carving.carve_free_space = true;
    const core::VoxelLattice lattice{Eigen::Vector3d::Zero(), vs};
    fusion::MultiSensorFuser fuser(lattice, ds.labels.numLabels(), {stream.info().name}, opt);
    fusion::MultiSensorFuser carved(lattice, ds.labels.numLabels(), {stream.info().name}, carving);
    open3d::pipelines::integration::ScalableTSDFVolume o3d(vs, opt.band_voxels * vs,
                                                           open3d::pipelines::integration::TSDFVolumeColorType::NoColor);
    const open3d::camera::PinholeCameraIntrinsic o3d_K(K.width, K.height, K.fx, K.fy, K.cx, K.cy);
    double ours_s = 0, peer_s = 0;
    std::vector<core::Frame> seen;  // every 10th frame, for the observed truth
    for (size_t i = 0; i < stream.size(); ++i) {
      core::Frame f = stream.load(i);
      core::Stopwatch t;
      fuser.integrate(0, f, K);
      ours_s += t.seconds();
      carved.integrate(0, f, K);
      open3d::geometry::Image depth, color;
      depth.Prepare(K.width, K.height, 1, 4);
      std::copy_n(f.depth_m.data(), f.depth_m.size(), depth.PointerAs<float>());
      color.Prepare(K.width, K.height, 1, 4);
      t = core::Stopwatch();
      o3d.Integrate(open3d::geometry::RGBDImage(color, depth), o3d_K, f.T_world_camera.inverse().matrix());
      peer_s += t.seconds();
      if (i % 10 == 0) {
        f.intensity = {};
        f.labels = {};
        seen.push_back(std::move(f));
      }
    }
    open3d::geometry::TriangleMesh ours = toOpen3d(pipeline::fusedTsdfSurface(fuser, ds.labels));
    open3d::geometry::TriangleMesh ours_carved = toOpen3d(pipeline::fusedTsdfSurface(carved, ds.labels));
    const auto peer = o3d.ExtractTriangleMesh();
    std::printf("%zu frames of %s (%dx%d), voxel %.3f m, truncation %.3f m; integration %.2f s semfuse, %.2f s Open3D\n",
                stream.size(), stream.info().name.c_str(), K.width, K.height, vs, opt.band_voxels * vs, ours_s, peer_s);

    open3d::utility::random::Seed(1);
    const auto truth_pts = truth->SamplePointsUniformly(samples);
    const auto ours_pts = ours.SamplePointsUniformly(samples);
    const auto carved_pts = ours_carved.SamplePointsUniformly(samples);
    const auto peer_pts = peer->SamplePointsUniformly(samples);
    std::vector<bool> observed(truth_pts->points_.size(), false);
#pragma omp parallel for schedule(dynamic, 1024)
    for (int64_t i = 0; i < int64_t(observed.size()); ++i) {
      const Eigen::Vector3d& p = truth_pts->points_[size_t(i)];
      for (const core::Frame& f : seen) {
        const Eigen::Vector3d c = f.T_world_camera.inverse() * p;
        if (c.z() < 0.05) continue;
        const int u = int(std::floor(K.fx * c.x() / c.z() + K.cx + 0.5)), v = int(std::floor(K.fy * c.y() / c.z() + K.cy + 0.5));
        if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
        if (std::abs(f.depth_m(u, v) - c.z()) < vs) {
          observed[size_t(i)] = true;
          break;
        }
      }
    }
    size_t num_observed = 0;
    for (bool o : observed) num_observed += o;
    std::printf("observed truth: %.1f %% of the truth's %d samples\n", 100.0 * num_observed / observed.size(), samples);
    std::printf("%-10s %10s %12s %12s %10s %10s %8s %10s %10s %8s\n", "method", "triangles", "acc mean mm", "acc med mm",
                "prec@1v", "rec@1v", "F@1v", "prec@2v", "rec@2v", "F@2v");
    const auto row = [&](const char* name, const open3d::geometry::TriangleMesh& mesh, const open3d::geometry::PointCloud& pts,
                         const std::vector<float>& completeness) {
      const std::vector<float> accuracy = distancesTo(*truth, pts);
      double mean = 0;
      for (float d : accuracy) mean += d;
      mean /= std::max<size_t>(1, accuracy.size());
      double f[2][3];
      for (int k = 0; k < 2; ++k) {
        const double tau = (k + 1) * vs;
        const double p = fraction(accuracy, tau), r = fraction(completeness, tau, &observed);
        f[k][0] = p;
        f[k][1] = r;
        f[k][2] = p + r > 0 ? 2 * p * r / (p + r) : 0;
      }
      std::printf("%-10s %10zu %12.2f %12.2f %10.4f %10.4f %8.4f %10.4f %10.4f %8.4f\n", name, mesh.triangles_.size(),
                  1e3 * mean, 1e3 * median(accuracy), f[0][0], f[0][1], f[0][2], f[1][0], f[1][1], f[1][2]);
    };
    row("semfuse", ours, *ours_pts, distancesTo(ours, *truth_pts));
    row("carved", ours_carved, *carved_pts, distancesTo(ours_carved, *truth_pts));
    row("open3d", *peer, *peer_pts, distancesTo(*peer, *truth_pts));
    // The two against each other, as the earlier comparison measured them.
    const std::vector<float> ours_to_peer = distancesTo(*peer, *ours_pts), peer_to_ours = distancesTo(ours, *peer_pts);
    const double p = fraction(ours_to_peer, vs), r = fraction(peer_to_ours, vs);
    std::printf("semfuse vs open3d at 1 voxel: precision %.4f recall %.4f F %.4f\n", p, r, 2 * p * r / (p + r));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_surface_accuracy: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
