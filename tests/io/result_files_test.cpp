// The formats of result directories and generated datasets: volumes.npz, summary.json,
// splits.json and the fused-scene cache, each read back as written and rejected clearly when
// malformed.
#include "io/result_summary.h"
#include "io/result_volumes.h"
#include "io/scene_cache.h"
#include "io/splits.h"

#include "common/test_data.h"
#include "core/error.h"
#include "core/feature_volume.h"

#include <gtest/gtest.h>

#include <fstream>

namespace semfuse::io {
namespace {

core::Grid smallGrid() {
  core::Grid g;
  g.origin_m = {0.5, -1.25, 2};
  g.voxel_size_m = 0.25;
  g.dims = {4, 3, 2};
  return g;
}

TEST(ResultVolumes, RoundTripGridLabelsAndObservedVoxels) {
  test::TempDir dir;
  const core::Grid g = smallGrid();
  const size_t n = static_cast<size_t>(g.numVoxels());
  std::vector<uint8_t> labels(n);
  std::vector<float> weight(n, 0.f), probs(n * 3);
  for (size_t v = 0; v < n; ++v) labels[v] = uint8_t(v % 3), weight[v] = v % 4 == 0 ? 2.f : 0.f;
  for (size_t i = 0; i < probs.size(); ++i) probs[i] = float(i) / 10;
  ResultVolumesWriter w(g);
  w.add("labels", labels);
  w.add("weight", weight);
  w.add("probabilities", probs, 3);
  EXPECT_THROW(w.add("short", std::vector<float>(n - 1)), std::invalid_argument);
  const std::string path = (dir.path() / "volumes.npz").string();
  w.write(path);

  const ResultVolumes r = readResultVolumes(path);
  EXPECT_TRUE(r.grid == g);
  EXPECT_EQ(r.labels().labels, labels);
  EXPECT_EQ(r.volume<float>("probabilities", 3), probs);
  EXPECT_EQ(r.arrays.at("probabilities").shape, (std::vector<int64_t>{2, 3, 4, 3}));  // [z, y, x, K]
  const std::vector<uint8_t> observed = r.observed();
  for (size_t v = 0; v < n; ++v) ASSERT_EQ(observed[v], v % 4 == 0);
  try {
    r.volume<float>("tsdf");
    FAIL();
  } catch (const core::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("missing array 'tsdf'"), std::string::npos) << e.what();
  }
  EXPECT_THROW(r.volume<float>("probabilities"), core::IoError);  // 3 channels, not 1
  EXPECT_THROW(r.volume<uint8_t>("weight"), core::IoError);       // float, not uint8
  EXPECT_THROW(readResultVolumes((dir.path() / "none.npz").string()), core::IoError);
}

TEST(ResultSummary, HeaderCountsAndReadErrors) {
  test::TempDir dir;
  const core::LabelSet labels{{"chair", "table"}};
  nlohmann::json s = summaryHeader("9.9", "semfuse fuse", {{"name", "x"}}, labels, smallGrid());
  EXPECT_EQ(s["num_labels"], 3);
  EXPECT_EQ(s["free_label"], 2);
  EXPECT_EQ(s["grid"]["dims"], nlohmann::json({4, 3, 2}));
  s["label_counts"] = labelCountsJson({0, 0, 2, 1, core::kUnknownLabel, 2, 2}, labels);
  EXPECT_EQ(s["label_counts"], nlohmann::json({{"chair", 2}, {"table", 1}, {"free", 3}}));
  writeSummary(dir.path().string(), s);
  const nlohmann::json back = readSummary(dir.path().string());
  EXPECT_EQ(back, s);
  EXPECT_EQ(summaryLabels(back, dir.path().string()), labels);

  try {
    readSummary((dir.path() / "nothing").string());
    FAIL();
  } catch (const core::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("summary.json"), std::string::npos) << e.what();
  }
  std::ofstream(dir.path() / "summary.json") << "{ not json";
  EXPECT_THROW(readSummary(dir.path().string()), core::IoError);
  EXPECT_THROW(summaryLabels(nlohmann::json::object(), "d"), core::IoError);
}

TEST(Splits, RoundTripAndClearErrors) {
  test::TempDir dir;
  core::SceneSplits s;
  s.train = {"scene_0000", "scene_0002"};
  s.val = {"scene_0001"};
  s.test = {"scene_0003"};
  s.seed = 42;
  writeSplits(dir.path().string(), s);
  const core::SceneSplits back = readSplits(dir.path().string());
  EXPECT_EQ(back.train, s.train);
  EXPECT_EQ(back.val, s.val);
  EXPECT_EQ(back.test, s.test);
  EXPECT_EQ(back.seed, 42u);
  try {
    readSplits((dir.path() / "missing").string());
    FAIL();
  } catch (const core::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("splits.json"), std::string::npos) << e.what();
  }
  std::ofstream(dir.path() / "splits.json") << R"({"train": ["a"]})";  // no val, no test
  EXPECT_THROW(readSplits(dir.path().string()), core::IoError);
}

core::SensorVolumes someVolumes(const core::Grid& g, int K, bool features) {
  core::SensorVolumes v = core::SensorVolumes::unobserved("kinect", g, K, features);
  for (size_t i = 0; i < v.data_term.size(); ++i) v.data_term[i] = 0.5f * float(i % 7) - 1;
  for (size_t i = 0; i < v.count.size(); ++i) v.count[i] = float(i % 3);
  for (size_t i = 0; i < v.features.size(); ++i) v.features[i] = float(i) / 100;
  return v;
}

TEST(SceneCache, ReadsBackWhatWasWrittenOnTheSameGridOnly) {
  test::TempDir dir;
  const core::Grid g = smallGrid();
  const SceneCacheKey key{0.25, 2.0, true};
  EXPECT_EQ(key.fileSuffix(), "v1-vs0.25-b2-f2");
  const SceneCacheKey split{0.05, 2.0, false, 10, 1, 2};  // the second half of the frames, every 10th
  EXPECT_EQ(split.fileSuffix(), "v1-vs0.05-b2-k10-p1of2");
  const std::string path = sceneCachePath((dir.path() / "scene_0000").string(), "kinect", key);
  EXPECT_EQ(path, (dir.path() / "scene_0000" / "kinect-v1-vs0.25-b2-f2.npz").string());
  EXPECT_FALSE(readSensorCache(path, g, "kinect", 3, true).has_value());  // nothing cached yet

  const core::SensorVolumes v = someVolumes(g, 3, true);
  writeSensorCache(path, g, v, 3);  // creates the scene's directory
  const auto back = readSensorCache(path, g, "kinect", 3, true);
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->name, "kinect");
  EXPECT_EQ(back->data_term, v.data_term);
  EXPECT_EQ(back->count, v.count);
  EXPECT_EQ(back->features, v.features);

  core::Grid moved = g;
  moved.origin_m.x() += 0.25;
  EXPECT_FALSE(readSensorCache(path, moved, "kinect", 3, true).has_value());  // another grid
  EXPECT_FALSE(readSensorCache(path, g, "kinect", 4, true).has_value());      // another K
  const std::string plain = sceneCachePath(dir.path().string(), "kinect", {0.25, 2.0, false});
  writeSensorCache(plain, g, someVolumes(g, 3, false), 3);
  EXPECT_FALSE(readSensorCache(plain, g, "kinect", 3, true).has_value());  // features needed
  EXPECT_TRUE(readSensorCache(plain, g, "kinect", 3, false).has_value());

  std::ofstream(path, std::ios::trunc) << "not a zip";  // e.g. a run killed mid-write elsewhere
  EXPECT_FALSE(readSensorCache(path, g, "kinect", 3, true).has_value());
}

TEST(SceneCache, CropsFilesReadBackAnyBoxOfTheVolumes) {
  test::TempDir dir;
  const core::Grid g = smallGrid();  // 4 × 3 × 2
  const core::SensorVolumes v = someVolumes(g, 3, true);
  const std::string path = sceneCropsPath((dir.path() / "s").string(), "kinect", {0.25, 2.0, true});
  EXPECT_FALSE(SensorCropReader::matches(path, g, 3, true));
  writeSensorCrops(path, g, v, 3);
  EXPECT_TRUE(SensorCropReader::matches(path, g, 3, true));
  EXPECT_FALSE(SensorCropReader::matches(path, g, 3, false));  // another channel count
  core::Grid other = g;
  other.dims.x() = 5;
  EXPECT_FALSE(SensorCropReader::matches(path, other, 3, true));
  EXPECT_THROW(SensorCropReader(path, other, 3, true), core::IoError);

  const SensorCropReader reader(path, g, 3, true);
  const Eigen::Vector3i b(1, 1, 0), e(4, 3, 2);  // a 3 × 2 × 2 box
  const core::SensorVolumes box = reader.read("kinect", b, e);
  ASSERT_EQ(box.count.size(), 12u);
  size_t n = 0;
  for (int k = b.z(); k < e.z(); ++k)
    for (int j = b.y(); j < e.y(); ++j)
      for (int i = b.x(); i < e.x(); ++i, ++n) {
        const size_t src = static_cast<size_t>(g.index(i, j, k));
        ASSERT_EQ(box.count[n], v.count[src]);
        for (int l = 0; l < 3; ++l) ASSERT_EQ(box.data_term[n * 3 + l], v.data_term[src * 3 + l]);
        for (int f = 0; f < core::kNumFeatures; ++f)
          ASSERT_EQ(box.features[n * core::kNumFeatures + f], v.features[src * core::kNumFeatures + f]);
      }
  // numpy reads it as a plain [z, y, x, channel] array.
  const MappedNpy raw(path);
  EXPECT_EQ(raw.shape(), (std::vector<int64_t>{2, 3, 4, 3 + 1 + core::kNumFeatures}));
}

}  // namespace
}  // namespace semfuse::io
