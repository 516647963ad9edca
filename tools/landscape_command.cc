// `regnet landscape`: slices of the registration energy around the ground-truth
// pose (cost heat map and surface, the LM step field per Jacobian kind, the
// convergence basin), plus the raw grids as CSV.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "core/eval/metrics.h"
#include "core/nn/model_problem.h"
#include "core/nn/regnet_model.h"
#include "core/solver/photometric_problem.h"
#include "core/util/check.h"
#include "loaders/io/dataset.h"
#include "tools/command_util.h"
#include "tools/commands.h"
#include "viz/chart.h"
#include "viz/display.h"
#include "viz/figure.h"
#include "viz/landscape.h"
#include "viz/png.h"
#include "viz/surface.h"

namespace regnet {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> items;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) items.push_back(item);
  }
  return items;
}

// "10deg" / "10" (degrees) / "0.1rad" for rotation axes; a plain number (depth
// units) for translation axes. Returns radians or depth units.
double ParseRange(const std::string& text, int axis) {
  std::string number = text;
  double scale = 1.0;
  auto strip = [&](const std::string& suffix) {
    if (number.size() > suffix.size() &&
        number.compare(number.size() - suffix.size(), suffix.size(), suffix) ==
            0) {
      number.resize(number.size() - suffix.size());
      return true;
    }
    return false;
  };
  const bool deg = strip("deg");
  const bool rad = !deg && strip("rad");
  REGNET_CHECK(IsRotationAxis(axis) || (!deg && !rad))
      << "--range '" << text << "' for translation axis " << PoseAxisName(axis)
      << " must be a plain number (depth units)";
  if (IsRotationAxis(axis) && !rad) scale = M_PI / 180.0;
  double value = 0.0;
  try {
    size_t used = 0;
    value = std::stod(number, &used);
    REGNET_CHECK(used == number.size()) << "";
  } catch (const std::exception&) {
    REGNET_THROW() << "--range: cannot read '" << text << "' as a number";
  }
  REGNET_CHECK(value > 0.0)
      << "--range values must be > 0, got '" << text << "'";
  return value * scale;
}

// Axis value as shown: degrees for rotations.
double Shown(int axis, double v) {
  return IsRotationAxis(axis) ? v * 180.0 / M_PI : v;
}
std::string AxisLabel(int axis) {
  return std::string(PoseAxisName(axis)) +
         (IsRotationAxis(axis) ? " (deg)" : "");
}

// A grid of values per cell as a heat-map image: x = axis 0, y = axis 1
// upwards.
ImageF GridImage(const LandscapeGridSpec& s,
                 const std::vector<double>& values) {
  ImageF image(s.grid, s.grid, 1);
  for (int j = 0; j < s.grid; ++j) {
    for (int i = 0; i < s.grid; ++i) {
      image.at(i, s.grid - 1 - j) =
          static_cast<float>(values[s.CellIndex(i, j)]);
    }
  }
  return image;
}

void SetAxes(const LandscapeGridSpec& s, ImagePanel* p) {
  p->x_label = AxisLabel(s.axes[0]);
  p->y_label = AxisLabel(s.axes[1]);
  p->x_min = Shown(s.axes[0], -s.half_ranges[0]);
  p->x_max = Shown(s.axes[0], s.half_ranges[0]);
  p->y_min = Shown(s.axes[1], -s.half_ranges[1]);
  p->y_max = Shown(s.axes[1], s.half_ranges[1]);
  p->nearest = true;
}

// A cross on the ground-truth cell (the centre of the image grid).
void AddGroundTruthMarker(const LandscapeGridSpec& s, ImagePanel* p) {
  const double c = s.grid / 2.0, r = std::max(0.8, s.grid / 40.0);
  p->overlay.push_back({c - r, c, c + r, c});
  p->overlay.push_back({c, c - r, c, c + r});
}

// Arrows of the projected LM steps from a subset of cells.
void AddStepArrows(const LandscapeSlice& slice, ImagePanel* p) {
  const LandscapeGridSpec& s = slice.spec;
  const auto steps = ProjectedSteps(slice);
  const int stride = std::max(1, (s.grid + 14) / 15);
  const double max_len = 0.95 * stride;
  for (int j = stride / 2; j < s.grid; j += stride) {
    for (int i = stride / 2; i < s.grid; i += stride) {
      const int cell = s.CellIndex(i, j);
      if (std::isnan(slice.cost[cell])) continue;
      double du = steps[cell][0], dv = -steps[cell][1];  // image y points down
      const double len = std::hypot(du, dv);
      if (len < 1e-9) continue;
      if (len > max_len) {
        du *= max_len / len;
        dv *= max_len / len;
      }
      const double x0 = i + 0.5, y0 = s.grid - 1 - j + 0.5;
      const double x1 = x0 + du, y1 = y0 + dv;
      p->overlay.push_back({x0, y0, x1, y1});
      const double head = 0.35 * std::hypot(du, dv);
      const double angle = std::atan2(dv, du);
      for (double side : {-1.0, 1.0}) {
        const double a = angle + M_PI + side * 0.45;
        p->overlay.push_back(
            {x1, y1, x1 + head * std::cos(a), y1 + head * std::sin(a)});
      }
    }
  }
}

struct JacobianRun {
  std::string name;
  LandscapeSlice slice;
  Basin basin;
};

}  // namespace

int RunLandscape(int argc, char** argv) {
  CLI::App app{
      "Slice the registration energy around the ground-truth pose of one pair "
      "over one or two of the six pose axes (tx ty tz rx ry rz of the left "
      "perturbation exp(delta) * T_gt): the cost (photometric, or with --model "
      "the model's feature-metric cost at one of its levels) as a heat map and "
      "a 3-D surface, the LM step field of each Jacobian kind (numerical; "
      "learned = the model's JPN at level 0) as arrows over the cost, and the "
      "convergence basin (K LM iterations from every cell, coloured by the "
      "final reprojection error, all kinds on one colour scale). Writes PNGs "
      "and landscape.csv to DIR. Needs an X display for the PNGs.",
      "regnet landscape"};
  std::string data, pair_name, axes_text = "rx,tz", range_text = "10deg,0.2",
                               jacobians_text = "numerical", model, out, size;
  int grid = 41, level = 0, num_levels = 4, iterations = 5, threads = 2,
      batch = 256;
  double lambda = 1e-3, basin_max = 10.0;
  bool no_basin = false, fixed_lambda = false, adaptive_lambda = false;
  std::string device = "cpu";
  app.add_option("DATA", data,
                 "DeMoN .h5 file, TUM directory or pair directory")
      ->required();
  app.add_option("--pair", pair_name, "the pair")->required();
  app.add_option("--axes", axes_text, "one or two of tx,ty,tz,rx,ry,rz")
      ->capture_default_str();
  app.add_option(
         "--range", range_text,
         "half-width per axis: rotations in degrees ('10deg', '10') or "
         "'0.1rad', translations in depth units; one value for all axes")
      ->capture_default_str();
  app.add_option("--grid", grid,
                 "cells per axis (odd: the ground truth is a cell)")
      ->capture_default_str();
  app.add_option("--jacobian", jacobians_text,
                 "comma list of numerical, learned")
      ->capture_default_str();
  app.add_option("--model", model,
                 "RegNet model file: the cost is the model's feature-metric "
                 "cost at --level (its 4 levels, 0 = coarsest = the JPN's "
                 "level); enables --jacobian learned");
  app.add_option("--device", device,
                 "with --model: LibTorch device (cpu, cuda, cuda:N)")
      ->capture_default_str();
  app.add_option("--level", level, "pyramid level to slice (0 = coarsest)")
      ->capture_default_str();
  app.add_option("--levels", num_levels,
                 "photometric pyramid levels built (not with --model)")
      ->capture_default_str();
  app.add_option("--size", size,
                 "working resolution WxH (default: stored; not with --model)");
  app.add_option("--lambda", lambda,
                 "LM damping of the step field and first step (default with "
                 "--model: the model's lm_lambda)")
      ->capture_default_str();
  app.add_option("--iterations", iterations,
                 "basin: LM iterations from each cell")
      ->capture_default_str();
  app.add_flag(
      "--fixed-lambda", fixed_lambda,
      "basin: take every step with constant damping (no acceptance test; the "
      "default with --model at level 0, as the learned methods solve)");
  app.add_flag("--adaptive-lambda", adaptive_lambda,
               "basin: accept a step only when it lowers the cost and adapt "
               "the damping (the default without --model)");
  app.add_option(
         "--basin-max", basin_max,
         "basin colour scale: reprojection error (% of width) at the top")
      ->capture_default_str();
  app.add_flag("--no-basin", no_basin, "skip the convergence basin");
  app.add_option("--threads", threads, "CPU threads")->capture_default_str();
  app.add_option("--batch", batch,
                 "basin: poses per batched evaluation (bounds memory)")
      ->capture_default_str();
  app.add_option("--out", out, "output directory")->required();
  return RunCommand(app, argc, argv, [&]() {
    RequireDisplay("regnet landscape");
    LandscapeGridSpec spec;
    for (const std::string& a : SplitList(axes_text))
      spec.axes.push_back(ParsePoseAxis(a));
    const auto ranges = SplitList(range_text);
    REGNET_CHECK(ranges.size() == 1 || ranges.size() == spec.axes.size())
        << "--range needs one value or one per axis, got '" << range_text
        << "'";
    for (size_t k = 0; k < spec.axes.size(); ++k) {
      spec.half_ranges.push_back(
          ParseRange(ranges[ranges.size() == 1 ? 0 : k], spec.axes[k]));
    }
    spec.grid = grid;
    spec.Check();
    REGNET_CHECK(basin_max > 0.0) << "--basin-max must be > 0";
    REGNET_CHECK(batch >= 1) << "--batch must be >= 1, got " << batch;
    const std::vector<std::string> kinds = SplitList(jacobians_text);
    REGNET_CHECK(!kinds.empty()) << "--jacobian needs at least one kind";
    bool want_learned = false;
    for (const std::string& k : kinds) {
      REGNET_CHECK(k == "numerical" || k == "learned")
          << "--jacobian: unknown kind '" << k
          << "' (expected numerical, learned)";
      want_learned = want_learned || k == "learned";
    }
    const bool with_model = !model.empty();
    REGNET_CHECK(with_model || !want_learned)
        << "--jacobian learned needs --model (a RegNet model with a Jacobian "
           "Prediction Network): the learned Jacobian belongs to the model's "
           "feature-metric cost; without --model the landscape is the "
           "photometric cost with the numerical Jacobian";
    REGNET_CHECK(!with_model || app.count("--levels") == 0)
        << "--levels does not apply with --model (the model has its own 4 "
           "feature levels; pick one with --level)";
    REGNET_CHECK(!with_model || size.empty())
        << "--size does not apply with --model (pairs are resized to the "
           "model's input size)";
    REGNET_CHECK(with_model || device == "cpu")
        << "--device applies to --model only";
    REGNET_CHECK(!(fixed_lambda && adaptive_lambda))
        << "--fixed-lambda and --adaptive-lambda exclude each other";

    auto dataset = OpenDataset(data);
    const ImagePair pair = dataset->ReadPair(dataset->IndexOf(pair_name));
    REGNET_CHECK(!pair.v0.depth.empty())
        << "pair '" << pair.name << "': the landscape needs v0's depth";
    const Rigid3d gt = pair.cam1_from_cam0();

    // The problem: the model's feature-metric one (both Jacobian kinds from
    // the same features) or the conventional photometric one.
    std::unique_ptr<ModelProblem> model_problem;
    std::unique_ptr<PhotometricProblem> photometric;
    DampingType damping = RegistrationOptions().damping;
    bool adaptive = !fixed_lambda;
    std::string cost_name = "photometric cost";
    if (with_model) {
      ModelProblemOptions mo;
      mo.device = device;
      mo.num_threads = threads;
      mo.batch_size = batch;
      model_problem = std::make_unique<ModelProblem>(model, pair, mo);
      const ModelProblem& mp = *model_problem;
      std::printf("landscape: %s\n", mp.info().Brief().c_str());
      REGNET_CHECK(level >= 0 && level < mp.NumLevels())
          << "--level " << level << " out of range: the model has "
          << mp.NumLevels() << " feature levels (0 = coarsest, the JPN's "
          << "level, to " << mp.NumLevels() - 1 << " = finest)";
      REGNET_CHECK(!want_learned || mp.HasLearnedJacobian())
          << "--jacobian learned: " << mp.info().path
          << " has no Jacobian Prediction Network (jacobian "
          << JacobianModeName(mp.info().config.jacobian_mode)
          << "); use --jacobian numerical";
      REGNET_CHECK(!want_learned || level == ModelProblem::kLearnedLevel)
          << "--jacobian learned: the JPN predicts the Jacobian at level "
          << ModelProblem::kLearnedLevel << " only, not at --level " << level;
      damping = mp.options().damping;
      // The damping the learned methods solve with: the model's fixed lambda,
      // fixed at level 0, adaptive at finer levels when the model says so.
      if (app.count("--lambda") == 0) lambda = mp.FixedLambda();
      if (!fixed_lambda && !adaptive_lambda)
        adaptive = level > 0 && mp.AdaptiveFineLevels();
      cost_name = "feature-metric cost";
      std::printf(
          "%s: feature-metric cost of model level %d of %d (%dx%d, "
          "%d channels), %d cells, lambda %g (%s)\n",
          pair.name.c_str(), level, mp.NumLevels(), mp.LevelWidth(level),
          mp.LevelHeight(level), mp.info().config.feature_channels[level],
          spec.NumCells(), lambda, adaptive ? "adaptive" : "fixed");
    } else {
      RegistrationOptions ro;
      ro.num_levels = num_levels;
      ro.initial_lambda = lambda;
      ro.num_threads = threads;
      if (!size.empty()) ParseSize(size, &ro.width, &ro.height);
      photometric = std::make_unique<PhotometricProblem>(pair, ro);
      damping = ro.damping;
      REGNET_CHECK(level >= 0 && level < photometric->NumLevels())
          << "--level " << level << " out of range: the pyramid has "
          << photometric->NumLevels() << " levels";
      std::printf(
          "%s: photometric cost of level %d of %d (%dx%d), %d cells, "
          "lambda %g (%s)\n",
          pair.name.c_str(), level, photometric->NumLevels(),
          photometric->LevelWidth(level), photometric->LevelHeight(level),
          spec.NumCells(), lambda, adaptive ? "adaptive" : "fixed");
    }
    std::fflush(stdout);
    auto make_evaluator = [&](const std::string& kind) -> CostStepEvaluator {
      if (!model_problem) return PhotometricEvaluator(photometric.get(), level);
      const ModelProblem* mp = model_problem.get();
      const ModelJacobianKind k = kind == "learned"
                                      ? ModelJacobianKind::kLearned
                                      : ModelJacobianKind::kNumerical;
      const int l = level;
      return [mp, l, k](const std::vector<Rigid3d>& poses, double lam) {
        return mp->Evaluate(poses, l, lam, k);
      };
    };

    std::vector<JacobianRun> runs;
    for (const std::string& kind : kinds) {
      JacobianRun run;
      run.name = kind;
      const CostStepEvaluator evaluator = make_evaluator(kind);
      run.slice = ComputeLandscapeSlice(spec, gt, evaluator, lambda);
      if (!no_basin) {
        BasinOptions bo;
        bo.iterations = iterations;
        bo.initial_lambda = lambda;
        bo.adaptive = adaptive;
        bo.damping = damping;
        bo.batch_size = batch;
        run.basin =
            ComputeBasin(spec, gt, evaluator, bo, [&](const Rigid3d& pose) {
              return ReprojectionErrorPercent(pair, pose);
            });
        int success = 0;
        for (double e : run.basin.final_error_pct) {
          success += e < kSuccessReprojectionPercent;
        }
        std::printf(
            "basin %s: %d iterations from %d cells in %.1f ms (%.1f ms with "
            "the reprojection errors); %.1f %% of cells end below %.0f %% "
            "reprojection error\n",
            kind.c_str(), iterations, spec.NumCells(), run.basin.iterations_ms,
            run.basin.time_ms, 100.0 * success / spec.NumCells(),
            kSuccessReprojectionPercent);
        std::fflush(stdout);
      }
      runs.push_back(std::move(run));
    }
    const LandscapeSlice& cost = runs.front().slice;
    const int min_cell = cost.MinCostCell();
    const int gt_cell = spec.GroundTruthCell();
    std::printf("%s minimum at cell %d (ground truth cell %d)\n",
                cost_name.c_str(), min_cell, gt_cell);

    fs::create_directories(out);
    std::vector<std::pair<std::string, const LandscapeSlice*>> steps;
    std::vector<std::pair<std::string, const Basin*>> basins;
    for (const auto& r : runs) {
      steps.push_back({r.name, &r.slice});
      if (!no_basin) basins.push_back({r.name, &r.basin});
    }
    WriteLandscapeCsv((fs::path(out) / "landscape.csv").string(), cost, steps,
                      basins,
                      with_model ? "feature_metric_cost" : "photometric_cost");

    const std::string where = pair.name + ", " + cost_name + ", level " +
                              std::to_string(level) +
                              (with_model ? " of the model" : "");
    double cmin = INFINITY, cmax = -INFINITY;
    for (double c : cost.cost) {
      if (std::isnan(c)) continue;
      cmin = std::min(cmin, c);
      cmax = std::max(cmax, c);
    }
    REGNET_CHECK(std::isfinite(cmin))
        << "pair '" << pair.name
        << "': no cell of the slice has enough valid pixels";
    if (!(cmax > cmin)) cmax = cmin + 1e-12;

    if (spec.axes.size() == 2) {
      // Heat map, then one step-field panel per Jacobian kind.
      Figure heat;
      heat.title = where;
      ImagePanel cp =
          ImagePanel::Scalar(cost_name, GridImage(spec, cost.cost),
                             ColorMap::kViridis, cmin, cmax, "cost");
      SetAxes(spec, &cp);
      AddGroundTruthMarker(spec, &cp);
      heat.panels.push_back(cp);
      for (const auto& r : runs) {
        ImagePanel sp = cp;
        sp.title = "LM step, " + r.name + " Jacobian";
        sp.overlay.clear();
        AddStepArrows(r.slice, &sp);
        AddGroundTruthMarker(spec, &sp);
        heat.panels.push_back(sp);
      }
      FigureOptions fo;
      fo.columns = static_cast<int>(heat.panels.size());
      fo.panel_width = 360;
      WriteFigurePng(heat, fo, (fs::path(out) / "cost_heatmap.png").string());

      SurfaceSpec surface;
      surface.nx = surface.ny = spec.grid;
      surface.values = cost.cost;
      surface.x_min = Shown(spec.axes[0], -spec.half_ranges[0]);
      surface.x_max = Shown(spec.axes[0], spec.half_ranges[0]);
      surface.y_min = Shown(spec.axes[1], -spec.half_ranges[1]);
      surface.y_max = Shown(spec.axes[1], spec.half_ranges[1]);
      surface.x_label = AxisLabel(spec.axes[0]);
      surface.y_label = AxisLabel(spec.axes[1]);
      surface.value_label = cost_name;
      surface.title = where;
      WritePng(RenderSurface(surface).image,
               (fs::path(out) / "cost_surface.png").string());

      if (!no_basin) {
        Figure bf;
        bf.title = pair.name + ", " + cost_name +
                   ": final reprojection error after " +
                   std::to_string(iterations) + " LM iterations (% of width)";
        for (const auto& r : runs) {
          ImagePanel bp = ImagePanel::Scalar(
              r.name + " Jacobian", GridImage(spec, r.basin.final_error_pct),
              ColorMap::kTurbo, 0.0, basin_max, "reproj %");
          SetAxes(spec, &bp);
          AddGroundTruthMarker(spec, &bp);
          bf.panels.push_back(bp);
        }
        FigureOptions fo2;
        fo2.columns = static_cast<int>(bf.panels.size());
        fo2.panel_width = 360;
        WriteFigurePng(bf, fo2, (fs::path(out) / "basin.png").string());
      }
    } else {
      // 1-D slices as line charts.
      const int axis = spec.axes[0];
      std::vector<double> xs(spec.grid);
      for (int i = 0; i < spec.grid; ++i) xs[i] = Shown(axis, spec.Value(0, i));
      auto valid_series = [&](const std::string& name,
                              const std::vector<double>& y) {
        LineSeries s;
        s.name = name;
        for (int i = 0; i < spec.grid; ++i) {
          if (std::isfinite(y[i])) {
            s.x.push_back(xs[i]);
            s.y.push_back(y[i]);
          }
        }
        return s;
      };
      LineChartSpec cc;
      cc.title = where;
      cc.x_label = AxisLabel(axis);
      cc.y_label = cost_name;
      cc.series.push_back(valid_series(cost_name, cost.cost));
      RenderLineChart(cc, (fs::path(out) / "cost.png").string());
      LineChartSpec sc;
      sc.title = pair.name + ": LM step along " + PoseAxisName(axis);
      sc.x_label = AxisLabel(axis);
      sc.y_label = "step " + AxisLabel(axis);
      for (const auto& r : runs) {
        std::vector<double> y(spec.grid);
        for (int i = 0; i < spec.grid; ++i) {
          y[i] = std::isnan(r.slice.cost[i])
                     ? NAN
                     : Shown(axis, r.slice.step[i][axis]);
        }
        sc.series.push_back(valid_series(r.name, y));
      }
      RenderLineChart(sc, (fs::path(out) / "step.png").string());
      if (!no_basin) {
        LineChartSpec bc;
        bc.title = pair.name + ": reprojection error after " +
                   std::to_string(iterations) + " LM iterations";
        bc.x_label = "initial offset, " + AxisLabel(axis);
        bc.y_label = "reprojection error (% of width)";
        LineSeries init =
            valid_series("initial", runs.front().basin.initial_error_pct);
        init.dashed = true;
        bc.series.push_back(init);
        for (const auto& r : runs) {
          bc.series.push_back(valid_series(r.name, r.basin.final_error_pct));
        }
        RenderLineChart(bc, (fs::path(out) / "basin.png").string());
      }
    }
    std::printf("wrote %s\n", out.c_str());
    return 0;
  });
}

}  // namespace regnet
