#include "eval/metrics.h"

#include "eval/point_index.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace semfuse::eval {

namespace {

bool isOccupied(uint8_t label, int free_label) { return label < free_label; }

/// Occupied voxels with a free 6-neighbour (GT: known free; prediction: labelled free).
std::vector<int64_t> surfaceVoxels(const core::LabelVolume& v, int free_label) {
  const core::Grid& g = v.grid;
  std::vector<int64_t> out;
  const int offsets[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  for (int k = 0; k < g.dims.z(); ++k)
    for (int j = 0; j < g.dims.y(); ++j)
      for (int i = 0; i < g.dims.x(); ++i) {
        const int64_t idx = g.index(i, j, k);
        if (!isOccupied(v.labels[idx], free_label)) continue;
        for (const auto& o : offsets) {
          const int a = i + o[0], b = j + o[1], c = k + o[2];
          if (g.contains(a, b, c) && v.labels[g.index(a, b, c)] == free_label) {
            out.push_back(idx);
            break;
          }
        }
      }
  return out;
}

double ratio(int64_t num, int64_t den) { return den > 0 ? static_cast<double>(num) / den : 0.0; }

}  // namespace

VolumeMetrics evaluateVolumes(const core::LabelVolume& pred, const core::LabelVolume& gt,
                              const core::LabelSet& labels,
                              const std::vector<uint8_t>* observed) {
  if (!(pred.grid == gt.grid))
    throw std::invalid_argument("evaluateVolumes: prediction grid (" + pred.grid.describe() +
                                ") differs from the ground-truth grid (" + gt.grid.describe() + ")");
  if (observed && observed->size() != gt.labels.size())
    throw std::invalid_argument("evaluateVolumes: observed mask size does not match the grid");
  const int free_label = labels.freeLabel();
  const int C = free_label;
  VolumeMetrics m;
  std::vector<int64_t> inter(C, 0), gt_count(C, 0), pred_count(C, 0);
  int64_t sa_correct = 0, fa_correct = 0, obs_correct = 0;
  for (size_t v = 0; v < gt.labels.size(); ++v) {
    const uint8_t g = gt.labels[v], p = pred.labels[v];
    if (g == core::kUnknownLabel) {
      ++m.gt_unknown;
      continue;
    }
    if (p < C) ++pred_count[p];
    if (g == free_label) {
      ++m.gt_free;
      fa_correct += p == free_label;
      continue;
    }
    if (g > free_label) throw std::invalid_argument("evaluateVolumes: ground truth label out of range");
    ++m.gt_occupied;
    ++gt_count[g];
    const bool correct = p == g;
    sa_correct += correct;
    inter[g] += correct;
    if (observed && (*observed)[v]) {
      ++m.observed_occupied;
      obs_correct += correct;
    }
  }
  m.semantic_accuracy = ratio(sa_correct, m.gt_occupied);
  m.free_accuracy = ratio(fa_correct, m.gt_free);
  m.sa_observed = ratio(obs_correct, m.observed_occupied);

  double iou_sum = 0;
  int iou_classes = 0;
  for (int c = 0; c < C; ++c) {
    ClassScore s;
    s.name = labels.classes[static_cast<size_t>(c)];
    s.gt_voxels = gt_count[c];
    s.pred_voxels = pred_count[c];
    const int64_t uni = gt_count[c] + pred_count[c] - inter[c];
    s.iou = ratio(inter[c], uni);
    if (gt_count[c] > 0) {
      iou_sum += s.iou;
      ++iou_classes;
    }
    m.classes.push_back(s);
  }
  m.miou = iou_classes ? iou_sum / iou_classes : 0;

  // Completion and surface distance on the boundaries of the occupied regions.
  const std::vector<int64_t> gt_surface = surfaceVoxels(gt, free_label);
  int64_t tp = 0;
  for (int64_t v : gt_surface) tp += isOccupied(pred.labels[v], free_label);
  m.gt_surface = static_cast<int64_t>(gt_surface.size());
  m.completion_tp_rate = ratio(tp, m.gt_surface);
  const std::vector<int64_t> pred_surface = surfaceVoxels(pred, free_label);
  if (!gt_surface.empty() && !pred_surface.empty()) {
    auto centres = [&](const std::vector<int64_t>& idx) {
      std::vector<Eigen::Vector3f> pts;
      pts.reserve(idx.size());
      for (int64_t v : idx) pts.push_back(gt.grid.coords(v).cast<float>());  // voxel units
      return pts;
    };
    std::vector<Eigen::Vector3f> pred_pts = centres(pred_surface);
    // Only reconstructed surface where the ground truth is known counts.
    pred_pts.erase(std::remove_if(pred_pts.begin(), pred_pts.end(),
                                  [&](const Eigen::Vector3f& p) {
                                    const Eigen::Vector3i c = p.cast<int>();
                                    return gt.labels[gt.grid.index(c.x(), c.y(), c.z())] ==
                                           core::kUnknownLabel;
                                  }),
                   pred_pts.end());
    if (!pred_pts.empty()) {
      const PointIndex index(centres(gt_surface));
      const std::vector<float> d = index.nearestDistances(pred_pts);
      double sum = 0;
      for (float x : d) sum += x;
      m.surface_distance_vox = sum / d.size();
    }
  }
  return m;
}

std::vector<Eigen::Vector3f> samplePoints(const core::TriangleMesh& mesh, size_t count,
                                          uint64_t seed) {
  if (mesh.triangles.empty()) throw std::invalid_argument("samplePoints: empty mesh");
  std::vector<double> cdf(mesh.triangles.size());
  double total = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3f a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]], c = mesh.vertices[tri[2]];
    total += 0.5 * (b - a).cross(c - a).norm();
    cdf[t] = total;
  }
  if (!(total > 0)) throw std::invalid_argument("samplePoints: mesh has zero area");
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::vector<Eigen::Vector3f> pts;
  pts.reserve(count);
  for (size_t i = 0; i < count; ++i) {
    const size_t t = std::min(cdf.size() - 1, static_cast<size_t>(std::upper_bound(cdf.begin(), cdf.end(), uniform() * total) - cdf.begin()));
    double r1 = uniform(), r2 = uniform();
    if (r1 + r2 > 1) {  // fold the square onto the triangle
      r1 = 1 - r1;
      r2 = 1 - r2;
    }
    const auto& tri = mesh.triangles[t];
    const Eigen::Vector3f a = mesh.vertices[tri[0]], b = mesh.vertices[tri[1]], c = mesh.vertices[tri[2]];
    pts.push_back(a + static_cast<float>(r1) * (b - a) + static_cast<float>(r2) * (c - a));
  }
  return pts;
}

MeshMetrics evaluateMeshes(const core::TriangleMesh& pred, const core::TriangleMesh& gt,
                           double threshold_m, size_t samples, uint64_t seed) {
  if (pred.triangles.empty() || gt.triangles.empty())
    throw std::invalid_argument("evaluateMeshes: empty mesh");
  MeshMetrics m;
  m.threshold_m = threshold_m;
  m.samples = samples;
  const std::vector<Eigen::Vector3f> p = samplePoints(pred, samples, seed);
  const std::vector<Eigen::Vector3f> g = samplePoints(gt, samples, seed + 1);
  const std::vector<float> d_pg = PointIndex(g).nearestDistances(p);
  const std::vector<float> d_gp = PointIndex(p).nearestDistances(g);
  auto summarise = [&](const std::vector<float>& d, double* mean, double* within) {
    double sum = 0;
    int64_t in = 0;
    for (float x : d) {
      sum += x;
      in += x <= threshold_m;
    }
    *mean = sum / d.size();
    *within = static_cast<double>(in) / d.size();
  };
  summarise(d_pg, &m.accuracy_m, &m.precision);
  summarise(d_gp, &m.completeness_m, &m.recall);
  m.fscore = m.precision + m.recall > 0 ? 2 * m.precision * m.recall / (m.precision + m.recall) : 0;
  return m;
}

}  // namespace semfuse::eval
