// The HTML report of a result directory (index.html): what it shows and that every file it
// references is there. The browser side is tests/report_browser_test.sh.
#include "pipeline/report.h"

#include "common/test_data.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/palette.h"
#include "io/result_summary.h"
#include "io/result_volumes.h"
#include "pipeline/evaluate_job.h"
#include "pipeline/fuse_job.h"
#include "pipeline/result_render.h"
#include "pipeline/simulate_job.h"
#include "sim/simulated_dataset.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace semfuse::pipeline {
namespace {

namespace fs = std::filesystem;

std::string readFile(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sim::SimulationOptions o;
    o.seed = 5;
    o.frames = 20;
    o.width = 96;
    o.height = 72;
    o.voxel_size_m = 0.1;
    o.sensors = {"kinect"};
    scene_ = std::make_unique<sim::SimulatedScene>(sim::simulateScene(o, sim::sensorSpecs(o), 0));
    scene_->dataset.ground_truth_visible = visibleVoxels(*scene_, o.width, o.height);
    result_ = (dir_.path() / "fused").string();
    fs::create_directories(result_);
    fusion::DatasetFusionOptions f;
    f.voxel_size_m = 0.1;
    fuseToDirectory(scene_->dataset, f, {"semfuse fuse --test", "auto"}, result_);
  }
  test::TempDir dir_;
  std::unique_ptr<sim::SimulatedScene> scene_;
  std::string result_;
};

TEST_F(ReportTest, FuseWritesAPageWithTheRenderLegendAndEveryFile) {
  const std::string html = readFile(fs::path(result_) / "index.html");
  ASSERT_FALSE(html.empty());
  EXPECT_NE(html.find("<!DOCTYPE html>"), std::string::npos);
  EXPECT_NE(html.find("Not scored yet"), std::string::npos);
  // Every picture the page shows is in the directory, the class render among them.
  const std::regex src("src=['\"]?([^'\" >]+)");
  int pictures = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator(); ++it, ++pictures)
    EXPECT_TRUE(fs::exists(fs::path(result_) / (*it)[1].str())) << (*it)[1].str();
  EXPECT_GE(pictures, 1);
  EXPECT_TRUE(fs::exists(fs::path(result_) / "report_classes.png"));
  // A link to every mesh of summary.json (the TSDF surface too), and the legend: every label
  // with its palette colour.
  const nlohmann::json summary = io::readSummary(result_);
  ASSERT_GE(summary.at("meshes").size(), 2u);
  for (const auto& m : summary.at("meshes"))
    EXPECT_NE(html.find("href='" + m.at("file").get<std::string>() + "'"), std::string::npos) << m.at("file");
  const core::LabelSet& labels = scene_->dataset.labels;
  for (int l = 0; l < labels.numLabels(); ++l) {
    const auto c = core::labelColor(l, labels.freeLabel());
    char colour[8];
    std::snprintf(colour, sizeof colour, "#%02x%02x%02x", c[0], c[1], c[2]);
    EXPECT_NE(html.find("background:" + std::string(colour) + "'></span></td><td>" + labels.name(l) + "</td>"),
              std::string::npos)
        << labels.name(l);
  }
}

TEST_F(ReportTest, ShowsTheMetricsOnceScoredAndEscapesWhatItQuotes) {
  Evaluation e = evaluateResult(result_, scene_->dataset);
  core::writeTextFile(result_ + "/metrics.json", e.json.dump(2));
  // A dataset name a browser would otherwise read as markup.
  nlohmann::json summary = io::readSummary(result_);
  summary["dataset"]["name"] = "<b>room & \"hall\"</b>";
  io::writeSummary(result_, summary);
  const std::string html = readFile(writeReport(result_));
  char sa[16];
  std::snprintf(sa, sizeof sa, "%.3f", e.volumes.semantic_accuracy);
  EXPECT_NE(html.find("<td>full</td><td class=n>" + std::string(sa) + "</td>"), std::string::npos) << sa;
  EXPECT_EQ(html.find("Not scored yet"), std::string::npos);
  EXPECT_NE(html.find("visible (the paper's protocol)"), std::string::npos);
  EXPECT_NE(html.find("&lt;b&gt;room &amp; &quot;hall&quot;&lt;/b&gt;"), std::string::npos);
  EXPECT_EQ(html.find("<b>room"), std::string::npos);
}

// The comparison figure: every panel from one camera (the same result twice gives identical
// pictures), titles above, and every class's colour in the legend below.
TEST_F(ReportTest, ComparisonFigureSharesOneCameraAndShowsTheLegend) {
  RenderView view;
  view.width = 160;
  view.height = 120;
  const std::vector<FigurePanel> panels{groundTruthPanel(scene_->dataset, false, "ground truth"),
                                        resultPanel(result_, "fused"), resultPanel(result_, "fused again")};
  const core::ColorImage f = comparisonFigure(panels, classLegend(scene_->dataset.labels), view, 3);
  const int title_h = 24, gap = 8;
  ASSERT_EQ(f.width(), 3 * view.width + 2 * gap);
  ASSERT_GT(f.height(), title_h + view.height);
  int differing = 0, drawn = 0;
  for (int v = 0; v < view.height; ++v)
    for (int u = 0; u < view.width; ++u)
      for (int c = 0; c < 3; ++c) {
        const uint8_t a = f(view.width + gap + u, title_h + v, c), b = f(2 * (view.width + gap) + u, title_h + v, c);
        differing += a != b;
        drawn += a != 255;
      }
  EXPECT_EQ(differing, 0);
  EXPECT_GT(drawn, view.width * view.height / 10);  // the room fills the panel
  // The legend (below the panels) holds each class's swatch colour.
  const core::LabelSet& labels = scene_->dataset.labels;
  for (int l = 0; l < labels.freeLabel(); ++l) {
    const auto c = core::labelColor(l, labels.freeLabel());
    bool found = false;
    for (int v = title_h + view.height; v < f.height() && !found; ++v)
      for (int u = 0; u < f.width() && !found; ++u)
        found = f(u, v, 0) == c[0] && f(u, v, 1) == c[1] && f(u, v, 2) == c[2];
    EXPECT_TRUE(found) << labels.name(l);
  }
  EXPECT_THROW(comparisonFigure({}, classLegend(labels), view, 1), std::invalid_argument);
}

// The error view: a result equal to the ground truth is right everywhere; one that labels
// everything free misses every occupied voxel.
TEST_F(ReportTest, ErrorPanelSortsVoxelsByOutcome) {
  const core::LabelVolume& gt = *scene_->dataset.ground_truth;
  auto result_with = [&](const std::vector<uint8_t>& labels, const std::string& name) {
    const std::string dir = (dir_.path() / name).string();
    fs::create_directories(dir);
    io::ResultVolumesWriter w(gt.grid);
    w.add("labels", labels);
    w.write(dir + "/volumes.npz");
    return dir;
  };
  std::vector<uint8_t> exact = gt.labels;
  for (auto& l : exact) l = l == core::kUnknownLabel ? scene_->dataset.labels.freeLabel() : l;
  const FigurePanel right = errorPanel(result_with(exact, "exact"), scene_->dataset, false, "exact");
  ASSERT_EQ(right.meshes.size(), 4u);
  EXPECT_FALSE(right.meshes[0].triangles.empty());
  for (int o = 1; o < 4; ++o) EXPECT_TRUE(right.meshes[static_cast<size_t>(o)].triangles.empty()) << "outcome " << o;
  EXPECT_EQ(right.meshes[0].vertex_colors.front(), errorLegend()[0].colour);
  const std::vector<uint8_t> empty(gt.labels.size(), static_cast<uint8_t>(scene_->dataset.labels.freeLabel()));
  const FigurePanel missed = errorPanel(result_with(empty, "empty"), scene_->dataset, false, "empty");
  EXPECT_TRUE(missed.meshes[0].triangles.empty());
  EXPECT_FALSE(missed.meshes[2].triangles.empty());
}

TEST(Report, NamesAMissingSummary) {
  test::TempDir dir;
  try {
    writeReport(dir.path().string());
    FAIL() << "expected an IoError";
  } catch (const core::IoError& e) {
    EXPECT_NE(std::string(e.what()).find("summary.json"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir.path() / "index.html"));
}

}  // namespace
}  // namespace semfuse::pipeline
