// figure_and_slice: for one pair of a DeMoN HDF5 file, writes
//   OUT/figure.png  the qualitative figure: I1, I2, and I2 warped into I1
//                   with its error map at the estimate of a method and at the
//                   identity start
//   OUT/slice.png   the photometric cost (paper Eq. 2) around the ground
//                   truth along one pose axis (a line chart) or two (a heat
//                   map), with slice.csv holding its values.
// Rendering needs an X display; without DISPLAY, viz starts a private Xvfb.
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>
#include <vector>

#include "core/methods/registration_method.h"
#include "core/solver/photometric_problem.h"
#include "core/util/check.h"
#include "core/util/string_util.h"
#include "loaders/io/dataset.h"
#include "viz/chart.h"
#include "viz/figure.h"
#include "viz/landscape.h"
#include "viz/pair_warp.h"

namespace {

struct Arguments {
  std::string data;
  std::string out;
  std::string pair;  // "" = the file's first pair
  std::string method = "conventional";
  std::vector<int> axes = {regnet::kRx};
  int grid = 41;
};

void PrintUsage(std::FILE* out) {
  std::fprintf(
      out,
      "usage: figure_and_slice DATA.h5 OUT_DIR [--pair NAME] [--method NAME]\n"
      "                        [--axes A[,B]] [--grid N]\n\n"
      "Writes OUT_DIR/figure.png (the pair, and I2 warped into I1 with its\n"
      "error map at the method's estimate and at the identity start), and\n"
      "OUT_DIR/slice.png with slice.csv (the photometric cost around the\n"
      "ground truth along one or two pose axes).\n\n"
      "  --pair NAME    the pair (default: the file's first)\n"
      "  --method NAME  classical method of the figure (default conventional)\n"
      "  --axes A[,B]   pose axes of the slice among tx ty tz rx ry rz\n"
      "                 (default rx): +-10 deg for rotations, +-0.2 depth\n"
      "                 units for translations\n"
      "  --grid N       cells per axis, odd (default 41)\n");
}

// The integer `text` of option `flag`; throws unless it is an integer in
// [lo, hi].
int ParseInt(const std::string& text, const char* flag, int lo, int hi) {
  char* end = nullptr;
  errno = 0;
  const long value = std::strtol(text.c_str(), &end, 10);
  REGNET_CHECK(!text.empty() && *end == '\0' && errno == 0 && value >= lo &&
               value <= hi)
      << flag << " must be an integer from " << lo << " to " << hi << ", not '"
      << text << "'";
  return static_cast<int>(value);
}

// Fills `args` from the command line; false when --help was asked for.
bool ParseArguments(int argc, char** argv, Arguments* args) {
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") return false;
    if (arg.rfind("--", 0) != 0) {
      positional.push_back(arg);
      continue;
    }
    REGNET_CHECK(i + 1 < argc) << arg << " needs a value";
    const std::string value = argv[++i];
    if (arg == "--pair") {
      args->pair = value;
    } else if (arg == "--method") {
      args->method = value;
    } else if (arg == "--axes") {
      args->axes.clear();
      for (const std::string& name : regnet::SplitList(value, ','))
        args->axes.push_back(regnet::ParsePoseAxis(name));
    } else if (arg == "--grid") {
      args->grid = ParseInt(value, "--grid", 3, 1001);
      REGNET_CHECK(args->grid % 2 == 1)
          << "--grid must be odd (the ground truth at the centre cell), not "
          << value;
    } else {
      REGNET_THROW() << "unknown option " << arg << " (see --help)";
    }
  }
  REGNET_CHECK(positional.size() == 2)
      << "expected DATA.h5 and OUT_DIR (see --help)";
  args->data = positional[0];
  args->out = positional[1];
  return true;
}

// I1, I2, and I2 warped into I1 with its error map at `cam1_from_cam0` and at
// the identity.
void WriteQualitativeFigure(const regnet::ImagePair& pair,
                            const std::string& label,
                            const regnet::Rigid3d& cam1_from_cam0,
                            const std::string& path) {
  using regnet::ImagePanel;
  regnet::Figure figure;
  figure.title = pair.name + ": " + label + " and the identity start";
  figure.panels = {ImagePanel::Rgb("I1 (v0)", pair.v0.image),
                   ImagePanel::Rgb("I2 (v1)", pair.v1.image)};
  for (const auto& [name, pose] :
       {std::make_pair(label, cam1_from_cam0),
        std::make_pair(std::string("identity"), regnet::Rigid3d::Identity())}) {
    const regnet::WarpedTarget warped =
        regnet::WarpTargetIntoSource(pair, pose);
    figure.panels.push_back(
        ImagePanel::Rgb("I2 warped, " + name, warped.image));
    figure.panels.push_back(ImagePanel::Scalar(
        "abs(I1 - I2w), " + name, warped.error, regnet::ColorMap::kInferno, 0.0,
        0.5, "grey levels (0-1)"));
  }
  regnet::FigureOptions options;
  options.columns = 2;
  regnet::WriteFigurePng(figure, options, path);
}

// Axis values as shown: degrees for rotations.
double Shown(int axis, double value) {
  return regnet::IsRotationAxis(axis) ? value * 180.0 / M_PI : value;
}
std::string AxisLabel(int axis) {
  return std::string(regnet::PoseAxisName(axis)) +
         (regnet::IsRotationAxis(axis) ? " (deg)" : " (depth units)");
}

// The photometric cost of the finest pyramid level over the slice: a line
// chart for one axis, a heat map for two.
void WriteCostSlice(const regnet::ImagePair& pair, const Arguments& args,
                    const std::string& png_path, const std::string& csv_path) {
  const regnet::PhotometricProblem problem(pair, regnet::RegistrationOptions());
  regnet::LandscapeProblem landscape;
  landscape.cam1_from_cam0_gt = pair.cam1_from_cam0();
  landscape.jacobians = {
      regnet::PhotometricLandscapeJacobian(&problem, problem.NumLevels() - 1)};
  regnet::LandscapeOptions options;
  options.spec.axes = args.axes;
  options.spec.half_ranges.clear();
  for (int axis : args.axes)
    options.spec.half_ranges.push_back(
        regnet::IsRotationAxis(axis) ? 10.0 * M_PI / 180.0 : 0.2);
  options.spec.grid = args.grid;
  options.basin = false;
  const regnet::LandscapeResult result =
      regnet::ComputeLandscape(landscape, options);
  regnet::WriteLandscapeCsv(csv_path, result, "photometric_cost");

  const regnet::LandscapeGridSpec& spec = result.spec;
  const std::vector<double>& cost = result.cost().cost;
  const std::string title =
      pair.name + ": photometric cost around the ground truth";
  if (spec.axes.size() == 1) {
    regnet::LineChartSpec chart;
    chart.title = title;
    chart.x_label = AxisLabel(spec.axes[0]);
    chart.y_label = "mean squared grey residual";
    regnet::LineSeries series;
    series.name = "photometric cost";
    for (int i = 0; i < spec.grid; ++i) {
      if (!std::isfinite(cost[i])) continue;
      series.x.push_back(Shown(spec.axes[0], spec.Value(0, i)));
      series.y.push_back(cost[i]);
    }
    chart.series = {series};
    regnet::RenderLineChart(chart, png_path);
    return;
  }
  // Row 0 of the image is the top: the largest value of the second axis.
  regnet::ImageF values(spec.grid, spec.grid, 1);
  double lo = INFINITY, hi = -INFINITY;
  for (int j = 0; j < spec.grid; ++j) {
    for (int i = 0; i < spec.grid; ++i) {
      const double c = cost[spec.CellIndex(i, j)];
      values.at(i, spec.grid - 1 - j) = static_cast<float>(c);
      if (std::isfinite(c)) lo = std::min(lo, c), hi = std::max(hi, c);
    }
  }
  REGNET_CHECK(hi >= lo) << "pair '" << pair.name
                         << "': no cell of the slice has enough valid pixels";
  regnet::ImagePanel panel = regnet::ImagePanel::Scalar(
      "photometric cost", values, regnet::ColorMap::kViridis, lo,
      hi > lo ? hi : lo + 1e-12, "cost");
  panel.nearest = true;
  panel.x_label = AxisLabel(spec.axes[0]);
  panel.y_label = AxisLabel(spec.axes[1]);
  panel.x_min = Shown(spec.axes[0], -spec.half_ranges[0]);
  panel.x_max = Shown(spec.axes[0], spec.half_ranges[0]);
  panel.y_min = Shown(spec.axes[1], -spec.half_ranges[1]);
  panel.y_max = Shown(spec.axes[1], spec.half_ranges[1]);
  regnet::Figure figure;
  figure.title = title;
  figure.panels = {panel};
  regnet::FigureOptions figure_options;
  figure_options.columns = 1;
  figure_options.panel_width = 400;
  regnet::WriteFigurePng(figure, figure_options, png_path);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    Arguments args;
    if (!ParseArguments(argc, argv, &args)) {
      PrintUsage(stdout);
      return 0;
    }
    const auto dataset = regnet::OpenDataset(args.data);
    REGNET_CHECK(dataset->NumPairs() > 0) << args.data << " holds no pairs";
    const regnet::ImagePair pair =
        dataset->ReadPair(args.pair.empty() ? 0 : dataset->IndexOf(args.pair));
    REGNET_CHECK(!pair.v0.depth.empty())
        << "pair '" << pair.name
        << "': the figure and the slice need v0's depth";
    std::filesystem::create_directories(args.out);
    const std::filesystem::path out(args.out);

    const auto method =
        regnet::CreateRegistrationMethod(args.method, regnet::MethodOptions());
    const regnet::RegistrationResult result =
        method->Register(pair, regnet::Rigid3d::Identity());
    std::printf("%s on %s: %s\n", method->Name().c_str(), pair.name.c_str(),
                result.summary.BriefReport().c_str());
    WriteQualitativeFigure(pair, method->Name(), result.cam1_from_cam0,
                           (out / "figure.png").string());
    WriteCostSlice(pair, args, (out / "slice.png").string(),
                   (out / "slice.csv").string());
    std::printf("wrote %s, %s and %s\n", (out / "figure.png").c_str(),
                (out / "slice.png").c_str(), (out / "slice.csv").c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "figure_and_slice: error: %s\n", e.what());
    return 1;
  }
}
