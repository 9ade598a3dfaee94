// The output folder of `profiles`: tables, DXF, centreline and the figures (drawn by tk_report).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/report/profile_figures.hpp"
#include "tk/tunnel/profiles_run.hpp"

namespace tk::tunnel {
namespace {

namespace fs = std::filesystem;

report::ProfilePlot MakePlot(const SectionResult& s) {
  report::ProfilePlot plot;
  char title[128];
  std::snprintf(title, sizeof title, "Chainage %.2f m: RMSE %.1f cm raw, %.1f cm filtered", s.profile.frame.chainage_m,
                100 * s.profile.rmse_raw_m, 100 * s.profile.rmse_filtered_m);
  plot.title = title;
  plot.points = s.profile.points;
  plot.curve = s.profile.curve;
  plot.closed = s.profile.closed;
  plot.centre = s.profile.centre;
  plot.sector_rmse_m = s.profile.sector_rmse_m;
  for (const UnseenArc& u : s.profile.unseen) plot.unseen_deg.emplace_back(u.from_deg, u.to_deg);
  if (s.design) plot.design = s.design->design_polygon;
  if (s.epoch_b) plot.second = s.epoch_b->curve;
  return plot;
}

void WritePlan(const fs::path& path, const ProfilesResult& res) {
  report::PlanView plan;
  plan.title = "Plan view: centreline and sections";
  const std::size_t step = std::max<std::size_t>(1, res.cloud.points.size() / 200000);
  for (std::size_t i = 0; i < res.cloud.points.size(); i += step) plan.points.push_back(res.cloud.points[i].head<2>());
  for (const auto& p : res.centreline.centreline.samples()) plan.centreline.push_back(p.head<2>());
  for (const auto& s : res.sections) {
    const auto& f = s.profile.frame;
    const double half = 0.5 * s.profile.width_m;
    plan.marks.push_back({(f.origin - half * f.right).head<2>(), (f.origin + half * f.right).head<2>()});
  }
  report::WritePlanViewPng(path, plan);
}

void WriteRmseBoxPlot(const fs::path& path, const ProfilesResult& res) {
  report::BoxPlot box;
  box.title = "Section RMSE (Figure 10)";
  box.y_label = "RMSE [cm]";
  box.groups = {{"raw", {}}, {"filtered", {}}};
  for (const auto& s : res.sections) {
    box.groups[0].second.push_back(100 * s.profile.rmse_raw_m);
    if (std::isfinite(s.profile.rmse_filtered_m)) box.groups[1].second.push_back(100 * s.profile.rmse_filtered_m);
  }
  report::WriteBoxPlotPng(path, box);
}

std::vector<std::size_t> PlottedSections(const ProfilesResult& res, const ProfilePlotChoice& plots) {
  std::vector<std::size_t> chosen;
  if (res.sections.empty()) return chosen;
  for (double c : plots.chainages) {
    std::size_t best = 0;
    for (std::size_t i = 0; i < res.sections.size(); ++i) {
      if (std::abs(res.sections[i].profile.frame.chainage_m - c) <
          std::abs(res.sections[best].profile.frame.chainage_m - c)) {
        best = i;
      }
    }
    chosen.push_back(best);
  }
  if (plots.chainages.empty()) {
    const auto n = static_cast<std::size_t>(std::max(0, plots.count));
    for (std::size_t k = 0; k < n; ++k) chosen.push_back(res.sections.size() * (2 * k + 1) / (2 * n));
  }
  return chosen;
}

}  // namespace

void WriteProfilesFolder(const fs::path& d, const ProfilesResult& res, const nlohmann::json& results,
                         const ProfilePlotChoice& plots) {
  core::WriteFileAtomically(d / "profiles.json", [&](std::ostream& out) { out << results.dump(1) << '\n'; });
  WriteSectionsCsv(d / "sections.csv", res);
  WriteProfilesCsv(d / "profiles.csv", res);
  WriteProfilesDxf(d / "profiles.dxf", res);
  WriteCentreline(d / "centreline.ply", res);
  WriteCentreline(d / "centreline.csv", res);
  WriteCentreline(d / "centreline.dxf", res);
  WritePlan(d / "plan.png", res);
  WriteRmseBoxPlot(d / "rmse_boxplot.png", res);
  for (std::size_t i : PlottedSections(res, plots)) {
    char name[64];
    std::snprintf(name, sizeof name, "profile_%09.3f.png", res.sections[i].profile.frame.chainage_m);
    report::WriteProfilePlotPng(d / name, MakePlot(res.sections[i]));
  }
}

}  // namespace tk::tunnel
