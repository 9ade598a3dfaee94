// End-to-end: `synth tunnel` -> `profiles`, checked against the synth truth (the profile accuracy bars):
// centreline, profile fit, width/height/area, over/under-break, a planted convergence between two
// epochs, raw vs filtered RMSE; and the bad inputs (empty, NaN, not a tunnel, a too sparse section).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tk/io/ply.hpp"
#include "tk/core/statistics.hpp"
#include "tk/testing/csv.hpp"
#include "tk/testing/json.hpp"
#include "tk/testing/run_tool.hpp"
#include "tk/testing/temp_dir.hpp"
#include "tk/tunnel/design.hpp"
#include "tk/tunnel/section.hpp"

namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

// The acceptance bars.
constexpr double kCentrelineTolerance_m = 0.02;  // median distance to the true wall's centre
constexpr double kFitTolerance_m = 0.02;         // RMS of the fit to the true wall at 1 cm noise
constexpr double kMeasureRelTolerance = 0.01;    // width, height, area
constexpr double kBreakRelTolerance = 0.05;      // over- and under-break areas
constexpr double kConvergenceTolerance_m = 0.005;  // the planted (horizontal) convergence
constexpr double kPlantedConvergence_m = 0.03;

// The scene: 33 m (a straight and a gentle left bend), 1 cm range noise, the default roughness
// (3 cm RMS, 5 cm lookout per 3 m round, overbreak pockets), rails, duct, cables and pipe (removed
// through the labels), no cart. Stations 9, 12 and 21 sit on lookout steps (multiples of the 3 m
// round, where the wall comes back to the design line from 5 cm beyond it within 0.2 m), the
// others between them.
constexpr double kWidth_m = 5.5;
constexpr double kHeight_m = 4.8;
const std::vector<double> kStations = {7, 9, 10, 12, 16, 21, 25};
// The streamed run (default) and --in-memory run the same pipeline: they agree up to rounding.
constexpr double kPathsLength_m = 1e-3;
constexpr double kPathsRmse_m = 1e-4;
constexpr double kPathsAreaRel = 1e-4;
// The cloud in the other formats profiles streams (PLY is the default run's).
constexpr const char* kOtherFormats[] = {"las", "xyz", "pcd"};
// The design profiles compares with: narrower and taller than the synth's own 5.5 x 4.8, so both
// over-break (walls) and under-break (crown) are large against the noise floor of the areas
// (measured ~0.005 m^2, which is 5-20 % of the few hundredths of a m^2 of under-break a tunnel
// has against its own design).
constexpr double kDesignWidth_m = 5.2;
constexpr double kDesignHeight_m = 5.0;

using tk::testing::ReadCsvColumns;


double DistanceToPolyline(const std::vector<Eigen::Vector3d>& line, const Eigen::Vector3d& p, bool closed) {
  double best = 1e300;
  const std::size_t n = line.size();
  for (std::size_t i = 0; i + (closed ? 0 : 1) < n; ++i) {
    const Eigen::Vector3d& a = line[i];
    const Eigen::Vector3d& b = line[(i + 1) % n];
    const Eigen::Vector3d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(1e-18, ab.squaredNorm()), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

// The truth at one station from wall_profiles.csv.
struct TruthSection {
  std::vector<Eigen::Vector3d> wall;  // global coordinates, by angle
  std::vector<Eigen::Vector2d> wall_hv;  // section coordinates (design floor at v = 0)
  std::map<double, double> radius;       // by angle (deg) from (0, H/2)
  double width = 0, height = 0, area = 0;
  double Chord(double angle_deg) const { return radius.at(angle_deg) + radius.at(angle_deg + 180); }
};

std::map<double, TruthSection> ReadTruth(const fs::path& wall_profiles) {
  const auto c = ReadCsvColumns(wall_profiles);
  std::map<double, std::vector<std::size_t>> rows;
  for (std::size_t i = 0; i < c.at("chainage_m").size(); ++i) rows[c.at("chainage_m")[i]].push_back(i);
  std::map<double, TruthSection> out;
  for (const auto& [s, idx] : rows) {
    TruthSection t;
    double hmin = 1e300, hmax = -1e300, vmin = 1e300, vmax = -1e300;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      const std::size_t i = idx[k];
      t.wall.emplace_back(c.at("x")[i], c.at("y")[i], c.at("z")[i]);
      const double h = c.at("h_m")[i], v = c.at("v_m")[i];
      const std::size_t j = idx[(k + 1) % idx.size()];
      t.area += 0.5 * (h * c.at("v_m")[j] - c.at("h_m")[j] * v);
      hmin = std::min(hmin, h);
      hmax = std::max(hmax, h);
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
      t.wall_hv.emplace_back(h, v);
      t.radius[c.at("angle_deg")[i]] = c.at("radius_m")[i];
    }
    t.width = hmax - hmin;
    t.height = vmax - vmin;
    out[s] = t;
  }
  return out;
}

std::string Join(const std::vector<double>& v) {
  std::string s;
  for (double x : v) s += (s.empty() ? "" : ",") + std::to_string(x);
  return s;
}

std::vector<std::string> SynthArgs(const fs::path& out, double convergence_m) {
  return {"--seed", "11", "--threads", "2", "-q", "tunnel", "-o", out.string(),
          "--segment", "straight:16", "--segment", "left:40:25", "--offset", "500000", "4000000", "250",
          "--profile", "horseshoe", "--width", std::to_string(kWidth_m), "--height", std::to_string(kHeight_m),
          "--spacing", "0.04", "--noise", "0.01", "--noise-per-m", "0", "--carts", "0",
          "--station-step", "1", "--angle-step", "0.25", "--convergence", std::to_string(convergence_m)};
}

class ProfilesOnSynthTunnel : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new tk::testing::TempDir();
    const fs::path d = dir_->path();
    synth_a_ = tk::testing::RunTool("synth", SynthArgs(d / "a", 0.0));
    synth_b_ = tk::testing::RunTool("synth", SynthArgs(d / "b", kPlantedConvergence_m));
    if (synth_a_.exit_code != 0 || synth_b_.exit_code != 0) return;
    auto args = [&](const std::string& out, double design_w, double design_h) {
      return std::vector<std::string>{
          (d / "a/cloud.ply").string(), "-o", (d / out).string(), "-q", "--threads", "2", "--plots", "0",
          "--design", "horseshoe:" + std::to_string(design_w) + ":" + std::to_string(design_h),
          "--design-alignment", (d / "a/centreline.csv").string(), "--design-alignment-height",
          std::to_string(kHeight_m / 2), "--alignment-chainage", "--chainages", Join(kStations)};
    };
    auto with = [](std::vector<std::string> a, const std::vector<std::string>& more) {
      a.insert(a.end(), more.begin(), more.end());
      return a;
    };
    const std::vector<std::string> compare = {"--compare", (d / "b/cloud.ply").string()};
    run_ = tk::testing::RunTool("profiles", with(args("out", kDesignWidth_m, kDesignHeight_m), compare));
    // The same run in memory, and against the tunnel's own design.
    run_memory_ = tk::testing::RunTool(
        "profiles", with(args("out_memory", kDesignWidth_m, kDesignHeight_m), with(compare, {"--in-memory"})));
    run_own_ = tk::testing::RunTool("profiles", args("out_own", kWidth_m, kHeight_m));
    // The same cloud as LAS (0.1 mm steps), text and binary PCD, each streamed in chunks.
    for (const char* format : kOtherFormats) {
      const fs::path cloud = d / (std::string("a/cloud.") + format);
      std::vector<std::string> convert = {(d / "a/cloud.ply").string(), "-o", cloud.string(), "-q"};
      if (std::string(format) == "las") convert.insert(convert.end(), {"--scale", "0.0001"});
      auto r = tk::testing::RunTool("convert", convert);
      if (r.exit_code == 0) {
        auto a = args(std::string("out_") + format, kDesignWidth_m, kDesignHeight_m);
        a[0] = cloud.string();
        // LAS keeps the label as its classification.
        if (std::string(format) == "las") a.insert(a.end(), {"--label-field", "classification"});
        r = tk::testing::RunTool("profiles", with(a, compare));
        if (r.exit_code == 0 && std::string(format) == "las") {
          a[2] = (d / "out_las_memory").string();
          r = tk::testing::RunTool("profiles", with(a, with(compare, {"--in-memory"})));
        }
      }
      run_formats_.push_back(r);
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static const fs::path& dir() { return dir_->path(); }
  void SetUp() override {
    ASSERT_EQ(synth_a_.exit_code, 0) << synth_a_.err;
    ASSERT_EQ(synth_b_.exit_code, 0) << synth_b_.err;
    ASSERT_EQ(run_.exit_code, 0) << run_.err;
    ASSERT_EQ(run_memory_.exit_code, 0) << run_memory_.err;
    ASSERT_EQ(run_own_.exit_code, 0) << run_own_.err;
    ASSERT_EQ(run_formats_.size(), std::size(kOtherFormats));
    for (const auto& r : run_formats_) ASSERT_EQ(r.exit_code, 0) << r.err;
  }

  static tk::testing::TempDir* dir_;
  static tk::testing::ToolResult synth_a_, synth_b_, run_, run_memory_, run_own_;
  static std::vector<tk::testing::ToolResult> run_formats_;
};
tk::testing::TempDir* ProfilesOnSynthTunnel::dir_ = nullptr;
tk::testing::ToolResult ProfilesOnSynthTunnel::synth_a_, ProfilesOnSynthTunnel::synth_b_,
    ProfilesOnSynthTunnel::run_, ProfilesOnSynthTunnel::run_memory_, ProfilesOnSynthTunnel::run_own_;
std::vector<tk::testing::ToolResult> ProfilesOnSynthTunnel::run_formats_;

// The centre of the true wall at each synth station: the middle of its (h, v) box (the centre
// profiles' sections take, PolarCentre), mapped to global coordinates by the station's own affine
// map (h, v) -> (x, y, z), fitted to its wall points. Stations within 2 m of the ends (which see
// the open tunnel ends) are left out.
std::vector<Eigen::Vector3d> TrueWallCentres(const fs::path& wall_profiles) {
  const std::map<double, TruthSection> truth = ReadTruth(wall_profiles);
  const double last = truth.rbegin()->first;
  std::vector<Eigen::Vector3d> out;
  for (const auto& [chainage, t] : truth) {
    if (chainage < 2.0 || chainage > last - 2.0) continue;
    const auto n = static_cast<Eigen::Index>(t.wall.size());
    Eigen::MatrixXd a(n, 3), b(n, 3);
    Eigen::Vector2d lo = t.wall_hv.front(), hi = lo;
    for (Eigen::Index i = 0; i < n; ++i) {
      a.row(i) << 1.0, t.wall_hv[i].x(), t.wall_hv[i].y();
      b.row(i) = (t.wall[i] - t.wall.front()).transpose();
      lo = lo.cwiseMin(t.wall_hv[i]);
      hi = hi.cwiseMax(t.wall_hv[i]);
    }
    const Eigen::MatrixXd map = a.colPivHouseholderQr().solve(b);
    const Eigen::Vector2d c = 0.5 * (lo + hi);
    out.push_back(t.wall.front() + (map.transpose() * Eigen::Vector3d(1.0, c.x(), c.y())));
  }
  return out;
}

// The median distance from the true wall's centres, and from the design axis at the same
// stations, to the centreline profiles wrote.
struct CentrelineError {
  double to_wall_centre_m = 0, to_design_axis_m = 0;
};
CentrelineError MeasureCentreline(const fs::path& synth_dir, const fs::path& profiles_dir) {
  const auto ours = ReadCsvColumns(profiles_dir / "centreline.csv");
  std::vector<Eigen::Vector3d> line;
  for (std::size_t i = 0; i < ours.at("x").size(); ++i) {
    line.emplace_back(ours.at("x")[i], ours.at("y")[i], ours.at("z")[i]);
  }
  const auto axis = ReadCsvColumns(synth_dir / "centreline.csv");
  const double last = axis.at("chainage_m").back();
  std::vector<double> to_centre, to_axis;
  for (const Eigen::Vector3d& c : TrueWallCentres(synth_dir / "wall_profiles.csv")) {
    to_centre.push_back(DistanceToPolyline(line, c, false));
  }
  for (std::size_t i = 0; i < axis.at("x").size(); ++i) {
    const double s = axis.at("chainage_m")[i];
    if (s < 2.0 || s > last - 2.0 || std::abs(s - std::round(s)) > 1e-9) continue;
    to_axis.push_back(DistanceToPolyline(line, {axis.at("x")[i], axis.at("y")[i], axis.at("z")[i]}, false));
  }
  EXPECT_GT(to_centre.size(), 20u);
  return {tk::core::Median(to_centre), tk::core::Median(to_axis)};
}

// The centreline is the centre of the excavated wall: the bar holds against the true wall's
// centre. The design axis is no truth for it at this precision: roughness, pockets and overbreak
// move the wall's own centre 14-15 mm off it (median |offset| over the stations, seeds 5, 7, 11).
// Measured: seed 11 14.0 mm from the wall's centre (15.3 mm from the design axis), seeds 5 and 7
// 11.4 and 16.1 mm (21.3 and 26.0 mm from the design axis).
TEST_F(ProfilesOnSynthTunnel, CentrelineWithinTwoCentimetresOfTheTruth) {
  const CentrelineError e = MeasureCentreline(dir() / "a", dir() / "out");
  std::printf("centreline, seed 11: %.1f mm from the true wall's centre, %.1f mm from the design axis\n",
              1000 * e.to_wall_centre_m, 1000 * e.to_design_axis_m);
  EXPECT_LT(e.to_wall_centre_m, kCentrelineTolerance_m);
}

// The same bar on two more seeds of the scene, tried after the defaults were chosen.
TEST(ProfilesCentreline, WithinTwoCentimetresOfTheTrueWallOnOtherSeeds) {
  tk::testing::TempDir dir;
  for (const int seed : {5, 7}) {
    const fs::path synth = dir.path() / ("s" + std::to_string(seed));
    auto args = SynthArgs(synth, 0.0);
    args[1] = std::to_string(seed);
    ASSERT_EQ(tk::testing::RunTool("synth", args).exit_code, 0);
    const fs::path out = dir.path() / ("p" + std::to_string(seed));
    const auto r = tk::testing::RunTool(
        "profiles", {(synth / "cloud.ply").string(), "-o", out.string(), "-q", "--threads", "2", "--plots", "0"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const CentrelineError e = MeasureCentreline(synth, out);
    std::printf("centreline, seed %d: %.1f mm from the true wall's centre, %.1f mm from the design axis\n",
                seed, 1000 * e.to_wall_centre_m, 1000 * e.to_design_axis_m);
    EXPECT_LT(e.to_wall_centre_m, kCentrelineTolerance_m) << "seed " << seed;
  }
}

bool OnLookoutStep(double chainage) { return std::abs(std::remainder(chainage, 3.0)) < 1e-6; }

enum class BreakAt { kOffSteps, kOnSteps, kNone };

// Fit and measures (every station) and over/under-break (the stations `at`) of the run in `out`
// against the truth, the design being `design_w` x `design_h` on the true axis.
void CheckAgainstTruth(const fs::path& dir, const std::string& out, double design_w, double design_h,
                       double min_break_m2, BreakAt at) {
  const auto truth = ReadTruth(dir / "a/wall_profiles.csv");
  std::ifstream in(dir / out / "profiles.json");
  const auto result = nlohmann::json::parse(in);
  const auto curves = ReadCsvColumns(dir / out / "profiles.csv");
  const auto& sections = result["sections"];
  ASSERT_EQ(sections.size(), kStations.size()) << result.dump(1).substr(0, 2000);
  const auto design = tk::tunnel::MakeDesignShape("horseshoe", design_w, design_h);
  for (const auto& s : sections) {
    const double c = s["chainage_m"].get<double>();
    SCOPED_TRACE("chainage " + std::to_string(c));
    ASSERT_TRUE(truth.count(c));
    const TruthSection& t = truth.at(c);
    // The fitted curve against the true wall at that station.
    double sum2 = 0;
    int n = 0;
    for (std::size_t i = 0; i < curves.at("chainage_m").size(); ++i) {
      if (std::abs(curves.at("chainage_m")[i] - c) > 1e-6) continue;
      const double e = DistanceToPolyline(t.wall, {curves.at("x")[i], curves.at("y")[i], curves.at("z")[i]}, true);
      sum2 += e * e;
      ++n;
    }
    ASSERT_GT(n, 100);
    EXPECT_LT(std::sqrt(sum2 / n), kFitTolerance_m);
    EXPECT_NEAR(s["width_m"].get<double>(), t.width, kMeasureRelTolerance * t.width);
    EXPECT_NEAR(s["height_m"].get<double>(), t.height, kMeasureRelTolerance * t.height);
    EXPECT_NEAR(s["area_m2"].get<double>(), t.area, kMeasureRelTolerance * t.area);
    EXPECT_LE(s["rmse_filtered_m"].get<double>(), s["rmse_raw_m"].get<double>());
    EXPECT_GE(s["outlier_share"].get<double>(), 0.0);
    EXPECT_LT(s["outlier_share"].get<double>(), 0.5);
    if (at == BreakAt::kNone || (at == BreakAt::kOffSteps && OnLookoutStep(c)) ||
        (at == BreakAt::kOnSteps && !OnLookoutStep(c))) {
      continue;
    }
    // Over/under-break of the true wall against the design on the true axis.
    tk::tunnel::Profile wall;
    wall.curve = t.wall_hv;
    const auto truth_break = tk::tunnel::CompareWithDesign(wall, design, Eigen::Vector2d::Zero(), 12);
    ASSERT_GT(truth_break.over_area_m2, min_break_m2);
    ASSERT_GT(truth_break.under_area_m2, min_break_m2);
    EXPECT_NEAR(s["design"]["over_area_m2"].get<double>(), truth_break.over_area_m2,
                kBreakRelTolerance * truth_break.over_area_m2);
    EXPECT_NEAR(s["design"]["under_area_m2"].get<double>(), truth_break.under_area_m2,
                kBreakRelTolerance * truth_break.under_area_m2);
  }
}

TEST_F(ProfilesOnSynthTunnel, FitsMeasuresAndBreakMatchTheTruth) {
  // A design narrower and taller than the tunnel: large over- and under-break. Fit and measures at
  // every station, break between the lookout steps.
  CheckAgainstTruth(dir(), "out", kDesignWidth_m, kDesignHeight_m, 0.3, BreakAt::kOffSteps);
}

// On the steps (9, 12, 21 m) the 0.3 m slab spans the lookout's 0.2 m ramp back to the design
// line; profiles undoes the wall's change along the axis on each side of the plane (the hinge of
// docs/profiles.md). Measured: over-break +0.2 / +0.2 / +1.0 %, under-break -0.3 / -0.4 / +0.3 %
// (with --along-axis none: +2.9 / +3.0 / +4.3 % and -5.1 / -7.0 / -5.5 %).
TEST_F(ProfilesOnSynthTunnel, BreakOnTheLookoutStepsMatchesTheTruth) {
  CheckAgainstTruth(dir(), "out", kDesignWidth_m, kDesignHeight_m, 0.3, BreakAt::kOnSteps);
}

// Against the tunnel's own design only roughness, lookout and pockets break the line: areas of
// 0.013-0.56 m^2, where the 1 cm range noise on this scene's 4 cm point spacing is not averaged
// down to 5 % (docs/profiles.md, "Is the estimator efficient and unbiased?": the 10 m under-break
// lies on 1.51 m of crown holding 282 slab points, 8.1 % at one standard error). So each area's
// seen part (the rays off the unseen arcs, in the truth too) is held to the method's 5 % plus
// three of the standard errors profiles reports for it, and those errors to at most a quarter of
// the area (a bound the scene's floor meets by three times) so the allowance cannot grow without
// limit. The fit and measures at every station as in the tests above.
TEST_F(ProfilesOnSynthTunnel, BreakAgainstTheTunnelsOwnDesignMatchesTheTruthWithinItsErrors) {
  constexpr double kMaxRelativeError = 0.25;
  CheckAgainstTruth(dir(), "out_own", kWidth_m, kHeight_m, 0.01, BreakAt::kNone);
  const auto truth = ReadTruth(dir() / "a/wall_profiles.csv");
  const auto result = tk::testing::ReadJson(dir() / "out_own/profiles.json");
  const auto design = tk::tunnel::MakeDesignShape("horseshoe", kWidth_m, kHeight_m);
  ASSERT_EQ(result["sections"].size(), kStations.size());
  int beyond_five = 0;
  for (const auto& s : result["sections"]) {
    const double c = s["chainage_m"].get<double>();
    SCOPED_TRACE("chainage " + std::to_string(c));
    const auto& d = s["design"];
    // The true wall in the run's section coordinates (its design origin), with the run's unseen
    // arcs about the run's profile centre.
    const Eigen::Vector2d origin(d["origin"][0].get<double>(), d["origin"][1].get<double>());
    tk::tunnel::Profile wall;
    for (const auto& q : truth.at(c).wall_hv) wall.curve.push_back(q + origin);
    wall.centre = Eigen::Vector2d(s["centre"][0].get<double>(), s["centre"][1].get<double>());
    for (const auto& u : s["unseen"]) {
      wall.unseen.push_back({u["from_deg"].get<double>(), u["to_deg"].get<double>(), u["length_m"].get<double>()});
    }
    const auto t = tk::tunnel::CompareWithDesign(wall, design, origin, 12);
    const double true_over = t.over_area_m2 - t.over_area_unseen_m2;
    const double true_under = t.under_area_m2 - t.under_area_unseen_m2;
    const double over = d["over_area_m2"].get<double>() - d["over_area_unseen_m2"].get<double>();
    const double under = d["under_area_m2"].get<double>() - d["under_area_unseen_m2"].get<double>();
    const double over_se = d["over_area_se_m2"].get<double>();
    const double under_se = d["under_area_se_m2"].get<double>();
    std::printf("%4.0f m seen over %.4f (truth %.4f, %+.1f %%, se %.1f %%), under %.4f (truth %.4f, %+.1f %%, "
                "se %.1f %%)\n",
                c, over, true_over, 100 * (over / true_over - 1), 100 * over_se / true_over, under, true_under,
                100 * (under / true_under - 1), 100 * under_se / true_under);
    ASSERT_GT(true_over, 0.01);
    ASSERT_GT(true_under, 0.01);
    EXPECT_GT(over_se, 0.0);
    EXPECT_GT(under_se, 0.0);
    EXPECT_LT(over_se, kMaxRelativeError * true_over);
    EXPECT_LT(under_se, kMaxRelativeError * true_under);
    EXPECT_NEAR(over, true_over, kBreakRelTolerance * true_over + 3 * over_se);
    EXPECT_NEAR(under, true_under, kBreakRelTolerance * true_under + 3 * under_se);
    beyond_five += (std::abs(over - true_over) > kBreakRelTolerance * true_over) +
                   (std::abs(under - true_under) > kBreakRelTolerance * true_under);
  }
  std::printf("seen areas beyond 5 %%: %d of %zu\n", beyond_five, 2 * kStations.size());
}

// Two profiles.json agree within the tolerances of the two paths.
void ExpectSameProfiles(const fs::path& first, const fs::path& second) {
  const auto a = tk::testing::ReadJson(first);
  const auto b = tk::testing::ReadJson(second);
  EXPECT_NEAR(a["centreline"]["length_m"].get<double>(), b["centreline"]["length_m"].get<double>(),
              kPathsLength_m);
  ASSERT_EQ(a["sections"].size(), b["sections"].size());
  for (std::size_t i = 0; i < a["sections"].size(); ++i) {
    const auto& sa = a["sections"][i];
    const auto& sb = b["sections"][i];
    SCOPED_TRACE("chainage " + std::to_string(sa["chainage_m"].get<double>()));
    EXPECT_NEAR(sa["chainage_m"].get<double>(), sb["chainage_m"].get<double>(), 1e-9);
    EXPECT_NEAR(sa["rmse_raw_m"].get<double>(), sb["rmse_raw_m"].get<double>(), kPathsRmse_m);
    EXPECT_NEAR(sa["rmse_filtered_m"].get<double>(), sb["rmse_filtered_m"].get<double>(), kPathsRmse_m);
    const double area = sa["area_m2"].get<double>();
    EXPECT_NEAR(sb["area_m2"].get<double>(), area, kPathsAreaRel * area);
    const double over = sa["design"]["over_area_m2"].get<double>();
    const double under = sa["design"]["under_area_m2"].get<double>();
    EXPECT_NEAR(sb["design"]["over_area_m2"].get<double>(), over, kPathsAreaRel * over);
    EXPECT_NEAR(sb["design"]["under_area_m2"].get<double>(), under, kPathsAreaRel * under);
    EXPECT_NEAR(sa["deformation"]["horizontal_convergence_m"].get<double>(),
                sb["deformation"]["horizontal_convergence_m"].get<double>(), kPathsRmse_m);
  }
}

TEST_F(ProfilesOnSynthTunnel, StreamedAndInMemoryRunsAgree) {
  ExpectSameProfiles(dir() / "out/profiles.json", dir() / "out_memory/profiles.json");
}

// Text and PCD hold the PLY's coordinates exactly: the same profiles. LAS rounds them to its
// 0.1 mm steps, which moves points across the subsampling cells (the centreline's length then
// moves by centimetres, docs/profiles.md), so its streamed run is held to the same file read whole.
TEST_F(ProfilesOnSynthTunnel, LasTextAndPcdStreamToTheSameProfiles) {
  ExpectSameProfiles(dir() / "out/profiles.json", dir() / "out_xyz/profiles.json");
  ExpectSameProfiles(dir() / "out/profiles.json", dir() / "out_pcd/profiles.json");
  ExpectSameProfiles(dir() / "out_las_memory/profiles.json", dir() / "out_las/profiles.json");
}

TEST_F(ProfilesOnSynthTunnel, PlantedConvergenceIsDetectedWithinHalfACentimetre) {
  const auto a = ReadTruth(dir() / "a/wall_profiles.csv");
  const auto b = ReadTruth(dir() / "b/wall_profiles.csv");
  const auto result = tk::testing::ReadJson(dir() / "out/profiles.json");
  for (const auto& s : result["sections"]) {
    const double c = s["chainage_m"].get<double>();
    SCOPED_TRACE("chainage " + std::to_string(c));
    ASSERT_TRUE(s.contains("deformation"));
    // The true chords through the section centre (0, H/2): horizontal wall to wall, vertical
    // crown to floor.
    const double true_horizontal = b.at(c).Chord(0.0) - a.at(c).Chord(0.0);
    const double true_vertical = b.at(c).Chord(90.0) - a.at(c).Chord(90.0);
    // The synth moves the walls in by half the convergence along the design normal, which at
    // mid-height is within 8 degrees of horizontal; the floor stays.
    EXPECT_NEAR(true_horizontal, -kPlantedConvergence_m, 0.002);
    EXPECT_NEAR(true_vertical, -kPlantedConvergence_m / 2, 0.002);
    EXPECT_NEAR(s["deformation"]["horizontal_convergence_m"].get<double>(), true_horizontal,
                kConvergenceTolerance_m);
    EXPECT_NEAR(s["deformation"]["vertical_convergence_m"].get<double>(), true_vertical,
                kConvergenceTolerance_m);
  }
}

// The wall no point sees. The truth is the synth's cloud itself: its wall points (label 0) in
// each section's slab (within thickness / 2 = 0.15 m of the plane profiles reports), as polar
// angles about the profile's centre in its frame. profiles keeps one point per 2.5 cm cell of
// them, so a reported arc, shrunk by one cell diagonal at each end, holds no truth point, and
// every stretch of the truth's slab longer than --unseen-gap (0.2 m, the default) without a
// point is a reported arc, its ends within one cell diagonal. The roof duct (synth: its axis at
// h = 1.5 m, 0.32 m under the roof; 47.5 deg from the section centre) shadows the wall beyond it
// from the scanner below: the truth has that stretch at every station, and profiles reports it.
TEST_F(ProfilesOnSynthTunnel, WallNoPointSeesIsReportedAsUnseen) {
  constexpr double kCell_m = 0.025 * 1.4142135623730951;  // one section cell's diagonal
  constexpr double kUnseenGap_m = 0.2;
  constexpr double kHalfSlab_m = 0.15;
  const tk::io::PointCloud cloud = tk::io::ReadPly(dir() / "a/cloud.ply");
  const auto* label = cloud.FindField("label");
  ASSERT_NE(label, nullptr);
  const auto result = tk::testing::ReadJson(dir() / "out/profiles.json");
  int duct_stations = 0;
  for (const auto& s : result["sections"]) {
    const double c = s["chainage_m"].get<double>();
    SCOPED_TRACE("chainage " + std::to_string(c));
    const Eigen::Vector3d o(s["origin"][0].get<double>(), s["origin"][1].get<double>(), s["origin"][2].get<double>());
    const Eigen::Vector3d n(s["normal"][0].get<double>(), s["normal"][1].get<double>(), s["normal"][2].get<double>());
    const Eigen::Vector3d right = n.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d up = right.cross(n).normalized();
    const Eigen::Vector2d centre(s["centre"][0].get<double>(), s["centre"][1].get<double>());
    // The truth slab: (angle about the centre in deg, section coordinates), by angle.
    std::vector<std::pair<double, Eigen::Vector2d>> truth;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (label->values[i] != 0) continue;
      const Eigen::Vector3d d = cloud.positions[i] + cloud.origin - o;
      if (std::abs(d.dot(n)) >= kHalfSlab_m || d.norm() > 15.0) continue;
      const Eigen::Vector2d q(d.dot(right), d.dot(up));
      double a = std::atan2(q.y() - centre.y(), q.x() - centre.x()) * 180 / kPi;
      if (a < 0) a += 360;
      truth.emplace_back(a, q);
    }
    ASSERT_GT(truth.size(), 1000u);
    std::sort(truth.begin(), truth.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    auto cell_deg = [&](double a) {  // one cell diagonal at the wall, in degrees, at angle a
      double r = 1e300;
      for (const auto& t : truth) {
        if (std::abs(std::remainder(t.first - a, 360.0)) < 2) r = std::min(r, (t.second - centre).norm());
      }
      return kCell_m / r * 180 / kPi;
    };
    std::vector<tk::tunnel::UnseenArc> reported;
    for (const auto& u : s["unseen"]) {
      reported.push_back({u["from_deg"].get<double>(), u["to_deg"].get<double>(), u["length_m"].get<double>()});
    }
    // (1) No truth point inside a reported arc (shrunk by a cell at each end).
    for (const auto& u : reported) {
      const double from = u.from_deg + cell_deg(u.from_deg), to = u.to_deg - cell_deg(u.to_deg);
      int inside = 0;
      for (const auto& t : truth) inside += tk::tunnel::OnArc(t.first, from, to) ? 1 : 0;
      EXPECT_EQ(inside, 0) << "arc " << u.from_deg << "-" << u.to_deg << " deg";
    }
    // (2) Every truth stretch without a point, longer than the option, is reported.
    for (std::size_t k = 0; k < truth.size(); ++k) {
      const auto& a = truth[k];
      const auto& b = truth[(k + 1) % truth.size()];
      const double gap = (b.second - a.second).norm();
      if (gap <= kUnseenGap_m + 2 * kCell_m) continue;  // within a cell of the bar either way
      const bool duct = a.first > 30 && b.first < 75;
      duct_stations += duct ? 1 : 0;
      const tk::tunnel::UnseenArc* match = nullptr;
      for (const auto& u : reported) {
        if (std::abs(std::remainder(u.from_deg - a.first, 360.0)) < cell_deg(a.first) &&
            std::abs(std::remainder(u.to_deg - b.first, 360.0)) < cell_deg(b.first)) {
          match = &u;
        }
      }
      std::printf("%5.1f m: truth %.1f-%.1f deg %.3f m%s, reported %s\n", c, a.first, b.first, gap,
                  duct ? " (duct)" : "",
                  match ? (std::to_string(match->from_deg) + "-" + std::to_string(match->to_deg) + " deg " +
                           std::to_string(match->length_m) + " m").c_str()
                        : "nothing");
      ASSERT_NE(match, nullptr) << "truth gap " << a.first << "-" << b.first << " deg, " << gap << " m";
      // Along the fitted curve against the chord between the truth points; the ends within a cell.
      EXPECT_NEAR(match->length_m, gap, 2 * kCell_m);
    }
    if (s.contains("design")) {
      EXPECT_LE(s["design"]["over_area_unseen_m2"].get<double>(), s["design"]["over_area_m2"].get<double>());
      EXPECT_LE(s["design"]["under_area_unseen_m2"].get<double>(), s["design"]["under_area_m2"].get<double>());
    }
  }
  // The duct's shadow at every station.
  EXPECT_EQ(duct_stations, static_cast<int>(kStations.size()));
  // sections.csv carries the same share and unseen break areas, row by row.
  const auto csv = ReadCsvColumns(dir() / "out/sections.csv");
  ASSERT_EQ(csv.at("unseen_share").size(), result["sections"].size());
  for (std::size_t k = 0; k < result["sections"].size(); ++k) {
    const auto& s = result["sections"][k];
    EXPECT_NEAR(csv.at("unseen_share")[k], s["unseen_share"].get<double>(), 1e-5);
    EXPECT_NEAR(csv.at("over_area_unseen_m2")[k], s["design"]["over_area_unseen_m2"].get<double>(), 1e-6);
    EXPECT_NEAR(csv.at("under_area_unseen_m2")[k], s["design"]["under_area_unseen_m2"].get<double>(), 1e-6);
  }
}

// Both paths report the same unseen arcs.
TEST_F(ProfilesOnSynthTunnel, StreamedAndInMemoryRunsReportTheSameUnseenWall) {
  const auto a = tk::testing::ReadJson(dir() / "out/profiles.json");
  const auto b = tk::testing::ReadJson(dir() / "out_memory/profiles.json");
  ASSERT_EQ(a["sections"].size(), b["sections"].size());
  for (std::size_t i = 0; i < a["sections"].size(); ++i) {
    const auto& ua = a["sections"][i]["unseen"];
    const auto& ub = b["sections"][i]["unseen"];
    ASSERT_EQ(ua.size(), ub.size()) << "section " << i;
    for (std::size_t k = 0; k < ua.size(); ++k) {
      EXPECT_NEAR(ua[k]["from_deg"].get<double>(), ub[k]["from_deg"].get<double>(), 0.01);
      EXPECT_NEAR(ua[k]["to_deg"].get<double>(), ub[k]["to_deg"].get<double>(), 0.01);
      EXPECT_NEAR(ua[k]["length_m"].get<double>(), ub[k]["length_m"].get<double>(), kPathsLength_m);
    }
    EXPECT_NEAR(a["sections"][i]["design"]["under_area_unseen_m2"].get<double>(),
                b["sections"][i]["design"]["under_area_unseen_m2"].get<double>(),
                kPathsAreaRel * a["sections"][i]["design"]["under_area_m2"].get<double>());
  }
}

// ---------------------------------------------------------------- bad inputs

class ProfilesBadInputs : public ::testing::Test {
 protected:
  tk::testing::TempDir dir_;
  tk::testing::ToolResult Run(const fs::path& cloud, std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {cloud.string(), "-o", (dir_ / "out").string(), "-q", "--plots", "0",
                                     "--report", (dir_ / "r.json").string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return tk::testing::RunTool("profiles", args);
  }
};

TEST_F(ProfilesBadInputs, EmptyNanAndNonTunnelCloudsAreDataErrors) {
  tk::io::PointCloud empty;
  tk::io::WritePly(dir_ / "empty.ply", empty);
  auto r = Run(dir_ / "empty.ply");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("empty.ply"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "out"));

  tk::io::PointCloud ball;
  for (int i = 0; i < 40000; ++i) {
    const double a = 2 * kPi * std::fmod(i * 0.6180339887, 1.0);
    const double z = 2.0 * (i + 0.5) / 40000 - 1.0;
    const double rho = std::sqrt(1 - z * z);
    ball.positions.emplace_back(3 * rho * std::cos(a), 3 * rho * std::sin(a), 3 * z);
  }
  tk::io::WritePly(dir_ / "ball.ply", ball);
  r = Run(dir_ / "ball.ply");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("not a tunnel"), std::string::npos) << r.err;

  // NaN coordinates in an ascii PLY (the binary writer refuses them).
  tk::testing::WriteBytes(dir_ / "nan.ply",
                          "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                          "property float z\nend_header\n0 0 0\nnan 1 1\n2 2 2\n");
  r = Run(dir_ / "nan.ply");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("nan.ply"), std::string::npos) << r.err;

  // A design alignment without a z column.
  tk::testing::WriteBytes(dir_ / "axis.csv", "chainage_m,x,y\n0,0,0\n10,10,0\n");
  r = Run(dir_ / "ball.ply", {"--design", "circle:6:6", "--design-alignment", (dir_ / "axis.csv").string()});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("axis.csv"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'z'"), std::string::npos) << r.err;
  // A negative unseen gap is a usage error that names the option.
  r = Run(dir_ / "ball.ply", {"--unseen-gap", "-1"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--unseen-gap"), std::string::npos) << r.err;
}

TEST_F(ProfilesBadInputs, TooSparseSectionIsSkippedWithAWarning) {
  ASSERT_EQ(tk::testing::RunTool("synth", {"--seed", "3", "-q", "tunnel", "-o", (dir_ / "t").string(),
                                           "--segment", "straight:24", "--spacing", "0.08", "--carts", "0"})
                .exit_code,
            0);
  // Heading 0: x is the chainage. Keep 1 in 500 points between 11 and 13 m.
  tk::io::PointCloud cloud = tk::io::ReadPly(dir_ / "t/cloud.ply");
  const auto* label = cloud.FindField("label");
  ASSERT_NE(label, nullptr);
  tk::io::PointCloud thin;
  thin.origin = cloud.origin;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (label->values[i] != 0) continue;  // wall points only
    const double x = cloud.positions[i].x() + cloud.origin.x();
    if (x > 11 && x < 13 && i % 500 != 0) continue;
    thin.positions.push_back(cloud.positions[i]);
  }
  tk::io::WritePly(dir_ / "thin.ply", thin);
  const auto r = Run(dir_ / "thin.ply", {"--design-alignment", (dir_ / "t/centreline.csv").string(),
                                         "--alignment-chainage", "--chainages", "6,12,18"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream in(dir_ / "r.json");
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report["results"]["sections"].size(), 2u);
  EXPECT_EQ(report["results"]["accuracy"]["skipped_sections"].get<int>(), 1);
  bool warned = false;
  for (const auto& w : report["warnings"]) warned |= w.get<std::string>().find("12.00") != std::string::npos;
  EXPECT_TRUE(warned) << report["warnings"].dump();
}

}  // namespace
