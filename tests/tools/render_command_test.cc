// regnet render / view / landscape end to end on a small synthetic data file.
#include "tools/render_command.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "loaders/io/dataset.h"
#include "loaders/synth/synth_generator.h"
#include "tests/test_util.h"
#include "tests/tools/command_test_util.h"
#include "tests/tools/synthetic_file.h"
#include "tests/viz/viz_test_util.h"
#include "viz/png.h"
#include "viz/point_cloud.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

// Runs `regnet ARGS...`; `out` gets stdout and stderr.
int RunTool(const std::vector<std::string>& args, std::string* out = nullptr) {
  const test::CommandOutput run = test::RunCommand(args);
  if (out) *out = run.out + run.err;
  return run.exit_code;
}

// One small synthetic pair with ground-truth depth, written once.
const std::string& SyntheticData() {
  static const std::string path = test::WriteSyntheticFile(
      test::MakeTempDir("render_command") + "/s.h5", 96, 72, 1, 1);
  return path;
}

std::string FirstPair() { return OpenDataset(SyntheticData())->PairNames()[0]; }

TEST(RenderCommand, FigureCloudAndPly) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = test::MakeTempDir("render_out");
  std::string out;
  ASSERT_EQ(
      RunTool({"render", SyntheticData(), "--pair", FirstPair(), "--method",
               "conventional", "--out", dir + "/fig.png", "--cloud",
               dir + "/cloud.png", "--ply", dir + "/cloud.ply", "--stride", "3",
               "--view-width", "200", "--view-height", "150"},
              &out),
      0)
      << out;
  const ImageRgb8 fig = ReadPng(dir + "/fig.png");
  test::KeepForInspection(fig, "render_command_figure");
  EXPECT_GT(fig.width(), 4 * 300);
  EXPECT_GT(test::CountColors(fig), 200u);
  const ImageRgb8 cloud = ReadPng(dir + "/cloud.png");
  EXPECT_GT(test::CountColors(cloud), 50u);
  // v0 (source) and v1 (target) each in their own colour.
  for (const Rgb8& c : {kSourceCloudColor, kTargetCloudColor}) {
    int n = 0;
    for (int y = 0; y < cloud.height(); ++y) {
      for (int x = 0; x < cloud.width(); ++x) {
        n += cloud.at(x, y, 0) == c[0] && cloud.at(x, y, 1) == c[1] &&
             cloud.at(x, y, 2) == c[2];
      }
    }
    EXPECT_GT(n, 100) << "no cloud point in colour " << int(c[0]) << ","
                      << int(c[1]) << "," << int(c[2]);
  }
  // Both views back-projected at stride 3 where they have depth.
  const ImagePair pair = OpenDataset(SyntheticData())->ReadPair(0);
  size_t expected = 0;
  for (const ImageF* d : {&pair.v0.depth, &pair.v1.depth}) {
    for (int y = 0; y < d->height(); y += 3) {
      for (int x = 0; x < d->width(); x += 3) expected += d->at(x, y) > 0.0f;
    }
  }
  EXPECT_EQ(ReadPly(dir + "/cloud.ply").size(), expected);
  EXPECT_NE(out.find("conventional: rot"), std::string::npos) << out;
}

TEST(RenderCommand, VectorFiguresAtAPhysicalSize) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = test::MakeTempDir("render_vector");
  std::string out;
  ASSERT_EQ(RunTool({"render",        SyntheticData(),
                     "--pair",        FirstPair(),
                     "--method",      "conventional",
                     "--out",         dir + "/fig.png",
                     "--cloud",       dir + "/cloud.png",
                     "--viewpoint",   "overview",
                     "--stride",      "3",
                     "--format",      "png,pdf,svg",
                     "--figure-size", "17cm",
                     "--dpi",         "150"},
                    &out),
            0)
      << out;
  // 17 cm at 150 dpi.
  EXPECT_NEAR(ReadPng(dir + "/fig.png").width(), 17 / 2.54 * 150, 8);
  for (const char* name : {"fig", "cloud"}) {
    const std::string stem = dir + "/" + name;
    EXPECT_NEAR(test::PdfPageSize(stem + ".pdf")[0], 17 / 2.54 * 72, 3) << name;
    EXPECT_GT(test::CountColors(test::RenderPdfPage(stem + ".pdf")), 30u);
    const std::string texts = test::SvgTexts(stem + ".svg");
    EXPECT_NE(texts.find("conventional: rot"), std::string::npos) << name;
    EXPECT_NE(out.find(stem + ".svg"), std::string::npos) << out;
  }
  EXPECT_NE(test::SvgTexts(dir + "/fig.svg").find("grey levels"),
            std::string::npos)
      << "the error colour bars are labelled with their unit";
  EXPECT_NE(
      RunTool({"render", SyntheticData(), "--pair", FirstPair(), "--method",
               "conventional", "--out", dir + "/x.png", "--format", "png,eps"},
              &out),
      0);
  EXPECT_NE(out.find("unknown figure format 'eps'"), std::string::npos) << out;
}

TEST(RenderCommand, ResultJsonAndErrors) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = test::MakeTempDir("render_json");
  const ImagePair pair = OpenDataset(SyntheticData())->ReadPair(0);
  const Rigid3d gt = pair.cam1_from_cam0();
  std::ofstream(dir + "/r.json")
      << "{\"method\": \"file\", \"pairs\": [{\"name\": \"" << pair.name
      << "\", \"R\": [[" << gt.rotation(0, 0) << "," << gt.rotation(0, 1) << ","
      << gt.rotation(0, 2) << "],[" << gt.rotation(1, 0) << ","
      << gt.rotation(1, 1) << "," << gt.rotation(1, 2) << "],["
      << gt.rotation(2, 0) << "," << gt.rotation(2, 1) << ","
      << gt.rotation(2, 2) << "]], \"t\": [" << gt.translation.x() << ","
      << gt.translation.y() << "," << gt.translation.z() << "]}]}";
  std::string out;
  ASSERT_EQ(RunTool({"render", SyntheticData(), "--pair", pair.name, "--result",
                     dir + "/r.json", "--out", dir + "/f.png"},
                    &out),
            0)
      << out;
  EXPECT_NE(out.find("file: rot 0.00 deg"), std::string::npos) << out;
  // Exactly one pose source; a missing pair in the file names it.
  EXPECT_EQ(RunTool({"render", SyntheticData(), "--pair", pair.name, "--out",
                     dir + "/g.png"},
                    &out),
            1);
  std::ofstream(dir + "/empty.json") << "{\"pairs\": []}";
  EXPECT_EQ(RunTool({"render", SyntheticData(), "--pair", pair.name, "--result",
                     dir + "/empty.json", "--out", dir + "/g.png"},
                    &out),
            1);
  EXPECT_NE(out.find("no entry for pair"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(dir + "/g.png"));
}

TEST(ViewCommand, RendersOffscreenWithOut) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = test::MakeTempDir("view_out");
  std::string out;
  ASSERT_EQ(
      RunTool({"view", SyntheticData(), "--pair", FirstPair(), "--gt", "--out",
               dir + "/v.png", "--view-width", "160", "--view-height", "120"},
              &out),
      0)
      << out;
  EXPECT_EQ(ReadPng(dir + "/v.png").width(), 160);
}

TEST(RenderCommand, CallableWithOptions) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = test::MakeTempDir("render_direct");
  RenderCommandOptions options;
  options.pose.data = SyntheticData();
  options.pose.pair = FirstPair();
  options.pose.method = "open3d";
  options.out = dir + "/fig.png";
  options.panel_width = 120;
  const test::CommandOutput run = test::CaptureOutput([&]() {
    RenderCommand(options);
    return 0;
  });
  EXPECT_NE(run.out.find("open3d: rot"), std::string::npos) << run.out;
  EXPECT_GT(ReadPng(options.out).width(), 4 * 120);
}

TEST(ViewCommand, CallableWithOptions) {
  REGNET_REQUIRE_DISPLAY();
  ViewCommandOptions options;
  options.pose.data = SyntheticData();
  options.pose.pair = FirstPair();
  options.gt = true;
  options.out = test::MakeTempDir("view_direct") + "/v.png";
  options.cloud.width = 64;
  options.cloud.height = 48;
  const test::CommandOutput run = test::CaptureOutput([&]() {
    ViewCommand(options);
    return 0;
  });
  EXPECT_NE(run.out.find("points; ground truth"), std::string::npos) << run.out;
  EXPECT_EQ(ReadPng(options.out).height(), 48);
}

TEST(RenderCommandOptions, CheckRefusesBadValues) {
  RenderCommandOptions options;
  options.pose.data = "data.h5";
  options.pose.pair = "p";
  options.pose.method = "sift";
  options.out = "fig.png";
  EXPECT_NO_THROW(options.Check());
  RenderCommandOptions bad = options;
  bad.pose.result = "r.json";  // two pose sources
  test::ExpectRefused(bad, "--result");
  bad = options;
  bad.pose.mode = "stereo";
  test::ExpectRefused(bad, "--mode");
  bad = options;
  bad.pose.iterations = -1;
  test::ExpectRefused(bad, "--iterations");
  bad = options;
  bad.pose.threads = 0;
  test::ExpectRefused(bad, "--threads");
  bad = options;
  bad.pose.size = "1x";
  test::ExpectRefused(bad, "--size");
  bad = options;
  bad.pose.dataset.tum_stride = 0;
  test::ExpectRefused(bad, "--tum-stride");
  bad = options;
  bad.error_max = 0.0;
  test::ExpectRefused(bad, "--error-max");
  bad = options;
  bad.panel_width = 0;
  test::ExpectRefused(bad, "--panel-width");
  bad = options;
  bad.cloud.stride = 0;
  test::ExpectRefused(bad, "--stride");
  bad = options;
  bad.cloud.tint = 1.5;
  test::ExpectRefused(bad, "--tint");
  bad = options;
  bad.cloud.distance = 0.0;
  test::ExpectRefused(bad, "--distance");
  bad = options;
  bad.cloud.height = 0;
  test::ExpectRefused(bad, "--view-height");
  bad = options;
  bad.pose.threads = 100000;
  test::ExpectRefused(bad, "--threads");
  bad = options;
  bad.cloud.viewpoint = "top";
  test::ExpectRefused(bad, "--viewpoint");
  bad = options;
  bad.output.dpi = 5.0;
  test::ExpectRefused(bad, "--dpi");
}

TEST(RenderCommandOptions, ExistingOutputsNeedForce) {
  const std::string dir = test::MakeTempDir("render_command");
  RenderCommandOptions options;
  options.pose.data = "data.h5";
  options.pose.pair = "p";
  options.pose.method = "sift";
  options.out = dir + "/fig.png";
  options.cloud_png = dir + "/cloud.png";
  options.ply = dir + "/cloud.ply";
  const std::vector<std::pair<std::string, std::string>> outputs = {
      {options.out, "--out"},
      {options.cloud_png, "--cloud"},
      {options.ply, "--ply"}};
  for (const auto& [path, flag] : outputs) {
    std::ofstream(path) << "x";
    test::ExpectRefused(options, flag + " " + path + ": already exists");
    options.force = true;
    EXPECT_NO_THROW(options.Check());
    options.force = false;
    fs::remove(path);
  }
  ViewCommandOptions view;
  view.pose.data = "data.h5";
  view.pose.pair = "p";
  view.gt = true;
  view.out = dir + "/view.png";
  std::ofstream(view.out) << "x";
  test::ExpectRefused(view, "--out");
}

TEST(ViewCommandOptions, CheckRefusesBadValues) {
  ViewCommandOptions options;
  options.pose.data = "data.h5";
  options.pose.pair = "p";
  options.gt = true;  // no pose source needed
  EXPECT_NO_THROW(options.Check());
  ViewCommandOptions bad = options;
  bad.gt = false;
  test::ExpectRefused(bad, "--method");
  bad = options;
  bad.pose.pair = "";
  test::ExpectRefused(bad, "--pair");
  bad = options;
  bad.cloud.width = 0;
  test::ExpectRefused(bad, "--view-width");
}

TEST(LandscapeCommand, TwoAxesWritesGridsAndFigures) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = test::MakeTempDir("landscape_out") + "/l";
  std::string out;
  ASSERT_EQ(
      RunTool({"landscape", SyntheticData(), "--pair", FirstPair(), "--axes",
               "rx,tz", "--range", "4deg,0.05", "--grid", "9", "--iterations",
               "2", "--levels", "2", "--out", dir, "--format", "png,svg"},
              &out),
      0)
      << out;
  for (const char* f :
       {"landscape.csv", "cost_heatmap.png", "cost_surface.png", "basin.png",
        "cost_heatmap.svg", "cost_surface.svg", "basin.svg"}) {
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  }
  // Colour bars with units.
  EXPECT_NE(test::SvgTexts(dir + "/cost_heatmap.svg").find("grey level"),
            std::string::npos);
  EXPECT_NE(test::SvgTexts(dir + "/basin.svg").find("% of width"),
            std::string::npos);
  test::KeepForInspection(ReadPng(dir + "/cost_heatmap.png"),
                          "landscape_heatmap");
  test::KeepForInspection(ReadPng(dir + "/basin.png"), "landscape_basin");
  test::KeepForInspection(ReadPng(dir + "/cost_surface.png"),
                          "landscape_surface");
  std::ifstream csv(dir + "/landscape.csv");
  int rows = -1;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 81);
  EXPECT_NE(out.find("basin numerical"), std::string::npos) << out;
}

TEST(LandscapeCommand, OneAxisAndClearRefusals) {
  REGNET_REQUIRE_DISPLAY();
  const std::string dir = test::MakeTempDir("landscape_1d") + "/l";
  std::string out;
  ASSERT_EQ(RunTool({"landscape", SyntheticData(), "--pair", FirstPair(),
                     "--axes", "tz", "--range", "0.05", "--grid", "7",
                     "--iterations", "1", "--levels", "2", "--out", dir},
                    &out),
            0)
      << out;
  for (const char* f : {"cost.png", "step.png", "basin.png", "landscape.csv"}) {
    EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
  }
  EXPECT_EQ(RunTool({"landscape", SyntheticData(), "--pair", FirstPair(),
                     "--jacobian", "learned,numerical", "--out", dir + "2"},
                    &out),
            1);
  EXPECT_NE(out.find("--jacobian learned needs --model"), std::string::npos)
      << out;
  EXPECT_EQ(RunTool({"landscape", SyntheticData(), "--pair", FirstPair(),
                     "--axes", "rx,rx", "--out", dir + "3"},
                    &out),
            1);
}

}  // namespace
}  // namespace regnet
