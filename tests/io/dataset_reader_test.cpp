#include "io/dataset_reader.h"

#include <gtest/gtest.h>

#include "common/test_data.h"
#include "core/error.h"
#include "io_fixtures.h"

namespace semfuse::io {
namespace {

namespace fs = std::filesystem;
using testing::expectThrowContaining;
using testing::writeText;

TEST(DatasetFormat, ParsesAndNamesEveryFormat) {
  for (DatasetFormat f : {DatasetFormat::kAuto, DatasetFormat::kNative, DatasetFormat::kSevenScenes,
                          DatasetFormat::kTum, DatasetFormat::kScanNet, DatasetFormat::kNyuSscnet})
    EXPECT_EQ(parseDatasetFormat(formatName(f)), f);
  EXPECT_EQ(parseDatasetFormat("7scenes"), DatasetFormat::kSevenScenes);
  EXPECT_EQ(formatName(DatasetFormat::kScanNet), "scannet");
  expectThrowContaining<std::invalid_argument>([] { parseDatasetFormat("kitti"); },
                                               {"kitti", "auto, native, 7scenes, tum, scannet, nyu"});
}

TEST(DetectDatasetFormat, RecognisesEachLayoutByItsMarkerFiles) {
  test::TempDir tmp;
  writeText(tmp / "native" / "dataset.json", "{}");
  EXPECT_EQ(detectDatasetFormat((tmp / "native").string()), DatasetFormat::kNative);
  writeText(tmp / "7s" / "frame-000000.depth.png", "");
  EXPECT_EQ(detectDatasetFormat((tmp / "7s").string()), DatasetFormat::kSevenScenes);
  writeText(tmp / "7s-sub" / "rgbd-frames" / "frame-000042.depth.png", "");
  EXPECT_EQ(detectDatasetFormat((tmp / "7s-sub").string()), DatasetFormat::kSevenScenes);
  writeText(tmp / "tum" / "depth.txt", "");
  writeText(tmp / "tum" / "groundtruth.txt", "");
  EXPECT_EQ(detectDatasetFormat((tmp / "tum").string()), DatasetFormat::kTum);
  fs::create_directories(tmp / "scannet" / "intrinsic");
  fs::create_directories(tmp / "scannet" / "depth");
  EXPECT_EQ(detectDatasetFormat((tmp / "scannet").string()), DatasetFormat::kScanNet);
  writeText(tmp / "scene.sens", "");
  EXPECT_EQ(detectDatasetFormat((tmp / "scene.sens").string()), DatasetFormat::kScanNet);
  EXPECT_EQ(detectDatasetFormat((tmp / "native").string() + "/"), DatasetFormat::kNative);
}

TEST(DetectDatasetFormat, FailsClearlyOnUnknownInput) {
  test::TempDir tmp;
  expectThrowContaining<core::IoError>([&] { detectDatasetFormat((tmp / "absent").string()); },
                                       {"absent", "no such file or directory"});
  fs::create_directory(tmp / "empty");
  expectThrowContaining<core::IoError>([&] { detectDatasetFormat((tmp / "empty").string()); },
                                       {"empty", "unrecognised dataset layout", "dataset.json"});
  writeText(tmp / "file.txt", "x");
  expectThrowContaining<core::IoError>([&] { detectDatasetFormat((tmp / "file.txt").string()); },
                                       {"file.txt", "not a dataset directory"});
  // A 7-Scenes-looking file that is not numbered is not a frame.
  writeText(tmp / "odd" / "frame-abc.depth.png", "");
  EXPECT_THROW(detectDatasetFormat((tmp / "odd").string()), core::IoError);
}

TEST(OpenDataset, ExplicitFormatUsesThatReader) {
  test::TempDir tmp;
  fs::create_directory(tmp / "empty");
  // Each reader reports what it misses in the format it was asked for.
  expectThrowContaining<core::IoError>(
      [&] { openDataset((tmp / "empty").string(), DatasetFormat::kNative); }, {"dataset.json"});
  expectThrowContaining<core::IoError>(
      [&] { openDataset((tmp / "empty").string(), DatasetFormat::kSevenScenes); },
      {"no frames found in"});
  expectThrowContaining<core::IoError>(
      [&] { openDataset((tmp / "empty").string(), DatasetFormat::kTum); }, {"depth.txt"});
  expectThrowContaining<core::IoError>(
      [&] { openDataset((tmp / "empty").string(), DatasetFormat::kScanNet); }, {"depth"});
  expectThrowContaining<core::IoError>([&] { openDataset((tmp / "empty").string()); },
                                       {"unrecognised dataset layout"});
}

}  // namespace
}  // namespace semfuse::io
