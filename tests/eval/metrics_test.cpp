#include "eval/metrics.h"

#include <gtest/gtest.h>

namespace semfuse::eval {
namespace {

// A 4×1×1 line: labels 0 = chair, 1 = table, 2 = free, 255 = unknown.
core::LabelVolume line(std::vector<uint8_t> labels) {
  core::Grid g;
  g.dims = {static_cast<int>(labels.size()), 1, 1};
  g.voxel_size_m = 0.1;
  core::LabelVolume v(g);
  v.labels = std::move(labels);
  return v;
}

TEST(EvaluateVolumes, ExactScoresOnAHandMadeCase) {
  const core::LabelSet classes{{"chair", "table"}};
  const core::LabelVolume gt = line({0, 0, 1, 2, 2, 255});
  const core::LabelVolume pred = line({0, 1, 1, 2, 0, 0});
  const std::vector<uint8_t> observed = {1, 0, 1, 1, 1, 1};
  const VolumeMetrics m = evaluateVolumes(pred, gt, classes, &observed);
  EXPECT_EQ(m.gt_occupied, 3);
  EXPECT_EQ(m.gt_free, 2);
  EXPECT_EQ(m.gt_unknown, 1);
  EXPECT_DOUBLE_EQ(m.semantic_accuracy, 2.0 / 3);  // voxels 0 and 2
  EXPECT_DOUBLE_EQ(m.free_accuracy, 0.5);          // voxel 3 of 3, 4
  EXPECT_EQ(m.observed_occupied, 2);
  EXPECT_DOUBLE_EQ(m.sa_observed, 1.0);
  // chair: P = {0, 4}, G = {0, 1} → 1/3; table: P = {1, 2}, G = {2} → 1/2.
  EXPECT_DOUBLE_EQ(m.classes[0].iou, 1.0 / 3);
  EXPECT_DOUBLE_EQ(m.classes[1].iou, 0.5);
  EXPECT_DOUBLE_EQ(m.miou, (1.0 / 3 + 0.5) / 2);
  // GT surface voxels: occupied with a free neighbour → voxel 2 only; predicted occupied.
  EXPECT_DOUBLE_EQ(m.completion_tp_rate, 1.0);
  // Predicted surface (occupied next to predicted free): voxels 2 and 4; both at distance
  // 0 and 2 voxels from the GT surface voxel 2 → mean 1.
  EXPECT_DOUBLE_EQ(m.surface_distance_vox, 1.0);
}

TEST(EvaluateVolumes, UnobservedPredictionIsWrongAndGridsMustMatch) {
  const core::LabelSet classes{{"occupied"}};
  const VolumeMetrics m = evaluateVolumes(line({core::kUnknownLabel, 1}), line({0, 1}), classes);
  EXPECT_DOUBLE_EQ(m.semantic_accuracy, 0.0);
  EXPECT_DOUBLE_EQ(m.free_accuracy, 1.0);
  EXPECT_THROW(evaluateVolumes(line({0}), line({0, 1}), classes), std::invalid_argument);
}

core::TriangleMesh unitSquare(float z) {
  core::TriangleMesh m;
  m.vertices = {{0, 0, z}, {1, 0, z}, {1, 1, z}, {0, 1, z}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(EvaluateMeshes, ParallelSquaresAtKnownDistance) {
  // Two unit squares 2 cm apart: every distance is ≥ 0.02 and, away from the edges, exactly it.
  const MeshMetrics m = evaluateMeshes(unitSquare(0.02f), unitSquare(0.f), 0.03, 20000, 7);
  EXPECT_NEAR(m.accuracy_m, 0.02, 5e-4);
  EXPECT_NEAR(m.completeness_m, 0.02, 5e-4);
  EXPECT_DOUBLE_EQ(m.precision, 1.0);
  EXPECT_DOUBLE_EQ(m.fscore, 1.0);
  const MeshMetrics tight = evaluateMeshes(unitSquare(0.02f), unitSquare(0.f), 0.01, 20000, 7);
  EXPECT_DOUBLE_EQ(tight.fscore, 0.0);
}

TEST(SamplePoints, UniformByAreaAndDeterministic) {
  core::TriangleMesh m = unitSquare(0.f);
  // A second square 3× the side: 9× the area should get ~90 % of the samples.
  const int base = 4;
  for (const auto& v : std::vector<Eigen::Vector3f>{{10, 0, 0}, {13, 0, 0}, {13, 3, 0}, {10, 3, 0}})
    m.vertices.push_back(v);
  m.triangles.push_back({base, base + 1, base + 2});
  m.triangles.push_back({base, base + 2, base + 3});
  const auto a = samplePoints(m, 10000, 3), b = samplePoints(m, 10000, 3);
  EXPECT_EQ(a, b);
  int big = 0;
  for (const auto& p : a) big += p.x() >= 10;
  EXPECT_NEAR(big / 10000.0, 0.9, 0.015);
}

}  // namespace
}  // namespace semfuse::eval
