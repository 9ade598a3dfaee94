// profiles: tunnel centreline, cross-sections, profile fits, accuracy, over/under-break and
// deformation from a tunnel point cloud ([tunnel-pointnet] §2.3, §3.6). docs/profiles.md
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/tunnel/profiles_run.hpp"
#include "tk/tunnel/slab_projection.hpp"

namespace {

namespace fs = std::filesystem;
using namespace tk::tunnel;

}  // namespace

int main(int argc, char** argv) {
  return tk::core::RunTool("profiles", [&] {
    tk::core::ToolApp app(
        "profiles",
        "Tunnel centreline, curvature-adaptive cross-sections, periodic B-spline profile fits,\n"
        "their accuracy (raw/filtered RMSE, sector RMSE), width/height/area, over/under-break\n"
        "against a design (each area with its standard error from the range noise, and the part\n"
        "of it on wall no point sees) and deformation against a second epoch ([tunnel-pointnet]\n"
        "§2.3, §3.6).\n"
        "  profiles tunnel.ply -o out/ --report profiles.json\n"
        "  profiles tunnel.ply -o out/ --design horseshoe:5.5:4.8 --compare epoch2.ply");
    ProfilesOptions o;
    std::string input, output_dir, compare, design, design_file, design_alignment, method = "auto",
        spacing = "adaptive";
    std::vector<double> crop, design_offset, design_origin, plot_chainages;
    int plots = 3;
    auto& cli = app.cli();
    cli.add_option("input", input, "Tunnel point cloud (PLY, LAS, PCD, XYZ/CSV; read in chunks, see docs/profiles.md)")->required();
    cli.add_option("-o,--output", output_dir,
                   "Output folder: profiles.json, sections.csv, profiles.csv, profiles.dxf, "
                   "centreline.{ply,csv,dxf}, plan.png, rmse_boxplot.png, profile_*.png");
    // Preprocessing.
    cli.add_option("--label-field", o.preprocess.label_field, "Per-point label field")->capture_default_str();
    cli.add_option("--wall-label", o.preprocess.wall_label, "Keep points with this label (when the field exists)")
        ->capture_default_str();
    cli.add_flag("!--no-labels", o.preprocess.use_labels, "Ignore the label field (use every point)");
    cli.add_option("--sor-k", o.preprocess.sor_k, "Statistical outlier removal: neighbours (0 = off)")
        ->capture_default_str();
    cli.add_option("--sor-std-ratio", o.preprocess.sor_std_ratio, "SOR: keep mean k-NN distance <= mean + ratio * std")
        ->capture_default_str();
    cli.add_option("--voxel", o.preprocess.voxel_m, "Voxel down-sampling size [m] (0 = off)")->capture_default_str();
    cli.add_option("--section-voxel", o.preprocess.section_voxel_m,
                   "Down-sampling of each section's slab points [m] (0 = off: one point per "
                   "--voxel/2 cell)")
        ->capture_default_str();
    cli.add_option("--crop", crop, "Crop box in global coordinates: xmin,ymin,zmin,xmax,ymax,zmax")
        ->delimiter(',')->expected(6);
    // Centreline.
    cli.add_option("--centreline-method", method, "auto, distance ([tunnel-pointnet] §2.3.2) or graph")->capture_default_str();
    cli.add_option("--bin-length", o.centreline.bin_length_m, "Centreline bin length [m] (equal-count bins)")
        ->capture_default_str();
    cli.add_option("--min-centre-spacing", o.centreline.min_centre_spacing_m, "Drop centres closer than this [m]")
        ->capture_default_str();
    cli.add_option("--centreline-smoothing", o.centreline.smoothing, "Spline penalty per centre")->capture_default_str();
    cli.add_option("--centreline-control-spacing", o.centreline.control_spacing_m, "Spline control spacing [m]")
        ->capture_default_str();
    cli.add_option("--centreline-refine", o.centreline.refine_iterations, "Re-binning passes by chainage")
        ->capture_default_str();
    cli.add_option("--graph-voxel", o.centreline.graph_voxel_m, "Graph ordering: node voxel [m]")->capture_default_str();
    cli.add_option("--fold-tolerance", o.centreline.fold_tolerance_m,
                   "auto: switch to graph when |p - p0| drops this much along the tunnel [m] (0 = tunnel radius)")
        ->capture_default_str();
    bool in_memory = false;
    cli.add_flag("--in-memory", in_memory,
                 "Read the whole cloud into memory and run the two passes on it (same results; "
                 "for comparison) instead of streaming the file twice");
    cli.add_option("--max-points", o.max_points, "--in-memory: refuse larger inputs")->capture_default_str();
    cli.add_flag("!--no-axis-from-profiles", o.axis_from_profiles,
                 "Keep the bin-median centreline (default: move it to the bounding-box centres of "
                 "profiles fitted every --axis-spacing)");
    cli.add_option("--axis-spacing", o.axis_spacing_m, "Axis from profiles: spacing [m]")->capture_default_str();
    // Sections.
    cli.add_option("--spacing-mode", spacing, "adaptive, fixed or list")->capture_default_str();
    cli.add_option("--spacing", o.sections.spacing_m, "Section spacing (base spacing when adaptive) [m]")
        ->capture_default_str();
    cli.add_option("--min-spacing", o.sections.min_spacing_m, "Adaptive: smallest spacing [m]")->capture_default_str();
    cli.add_option("--curvature-alpha", o.sections.curvature_alpha, "Adaptive: ds = ds0 / (1 + alpha min(1, kappa R))")
        ->capture_default_str();
    cli.add_option("--curvature-reference-radius", o.sections.curvature_reference_radius_m, "Adaptive: R [m]")
        ->capture_default_str();
    cli.add_option("--chainages", o.sections.chainages, "List mode: chainages [m]")->delimiter(',');
    cli.add_option("--start-chainage", o.sections.start_chainage_m, "Chainage of the centreline start [m]")
        ->capture_default_str();
    cli.add_option("--end-margin", o.sections.end_margin_m, "No sections this close to the ends [m]")->capture_default_str();
    // Fit.
    cli.add_option("--thickness", o.fit.thickness_m, "Slab thickness [m]")->capture_default_str();
    std::string along_axis = "hinge";
    cli.add_option("--along-axis", along_axis,
                   "Slab points to the section plane: hinge (fit the wall's change along the tunnel on "
                   "each side of the plane and undo it, so a step within the slab does not shift the "
                   "profile) or none (project them as they are)")
        ->capture_default_str();
    std::string along_weight = "triangle";
    cli.add_option(
           "--along-weight", along_weight,
           "Weight of a slab point in the profile fit by its distance s from the plane: triangle "
           "(1 - |s| / (thickness / 2): half the slab's averaging of a wall curved along the "
           "tunnel) or uniform")
        ->capture_default_str();
    cli.add_option("--search-radius", o.fit.search_radius_m, "Slab candidate radius [m]")->capture_default_str();
    cli.add_option("--min-points", o.fit.min_points, "Skip sections with fewer slab points")->capture_default_str();
    cli.add_option("--profile-control-spacing", o.fit.control_spacing_m, "Profile spline control spacing [m]")
        ->capture_default_str();
    cli.add_option("--profile-smoothing", o.fit.smoothing,
                   "Profile spline penalty per point (per unit of the points' --along-weight)")
        ->capture_default_str();
    cli.add_option("--max-gap", o.fit.max_gap_deg, "Wider angular gaps make an open profile [deg]")->capture_default_str();
    cli.add_option("--unseen-gap", o.fit.unseen_gap_m,
                   "Report the arcs of a profile longer than this between consecutive slab points "
                   "along the curve as unseen (interpolated; 0: off) [m]")
        ->capture_default_str();
    cli.add_option("--rmse-threshold", o.fit.rmse_threshold_m, "Filtered RMSE threshold [m] (§3.6.2)")
        ->capture_default_str();
    cli.add_option("--sectors", o.fit.sectors, "Clock sectors for the sector RMSE")->capture_default_str();
    // Design and epochs.
    cli.add_option("--design", design,
                   "Design shape SHAPE:WIDTH:HEIGHT[:RISE] (horseshoe, arch, rectangle, circle) or a "
                   "JSON file of design parameters");
    cli.add_option("--design-polyline", design_file, "Design profile as an 'x y' text file");
    cli.add_option("--design-origin", design_origin, "Point of the polyline file that is the design origin (x,y)")
        ->delimiter(',')->expected(2);
    cli.add_option("--design-alignment", design_alignment,
                   "Design axis polyline (CSV with a header naming x,y,z [,chainage_m], or PLY; "
                   "global coordinates): places the design in every section");
    cli.add_option("--design-alignment-height", o.design_alignment_height_m,
                   "Height of the alignment above the design floor [m] (0: a floor/grade line; "
                   "H/2 for synth tunnel's centreline.csv)")
        ->capture_default_str();
    cli.add_flag("--alignment-chainage", o.chainage_from_alignment,
                 "Chainages (--chainages and the reported ones) are the design alignment's");
    cli.add_option("--design-offset", design_offset,
                   "Design origin at (h,v) from the centreline point instead of the fitted floor centre")
        ->delimiter(',')->expected(2);
    cli.add_option("--compare", compare, "Second epoch of the same tunnel (same coordinates): deformation");
    cli.add_option("--plots", plots, "Profile PNGs to write, evenly spread (0 = none)")->capture_default_str();
    cli.add_option("--plot-chainages", plot_chainages, "Write profile PNGs near these chainages")->delimiter(',');
    if (!app.Parse(argc, argv)) return 0;

    if (output_dir.empty() && app.common().report_path.empty()) {
      throw tk::UsageError("nothing to write: give -o DIR and/or --report FILE");
    }
    o.centreline.method = CentrelineMethodFromName(method);
    o.fit.along_axis = tk::tunnel::AlongAxisFromName(along_axis);
    o.fit.along_weight = tk::tunnel::AlongWeightFromName(along_weight);
    if (spacing == "adaptive") o.sections.mode = SpacingMode::kAdaptive;
    else if (spacing == "fixed") o.sections.mode = SpacingMode::kFixed;
    else if (spacing == "list") o.sections.mode = SpacingMode::kList;
    else throw tk::UsageError("--spacing-mode: adaptive, fixed or list");
    if (!o.sections.chainages.empty()) o.sections.mode = SpacingMode::kList;
    if (!crop.empty()) {
      o.preprocess.crop_min = Eigen::Vector3d(crop[0], crop[1], crop[2]);
      o.preprocess.crop_max = Eigen::Vector3d(crop[3], crop[4], crop[5]);
    }
    if (!design.empty() && !design_file.empty()) throw tk::UsageError("give --design or --design-polyline, not both");
    if (!design.empty()) o.design = DesignFromSpec(design);
    if (!design_file.empty()) {
      std::optional<Eigen::Vector2d> origin;
      if (!design_origin.empty()) origin = Eigen::Vector2d(design_origin[0], design_origin[1]);
      o.design = ReadDesignPolyline(design_file, origin);
    }
    if (!design_offset.empty()) o.design_offset = Eigen::Vector2d(design_offset[0], design_offset[1]);
    o.keep_points = true;
    if (!design_alignment.empty()) {
      auto polyline = ReadPolyline3d(design_alignment);
      o.design_alignment = std::move(polyline.points);
      o.design_alignment_chainages = std::move(polyline.chainages);
    }
    std::string why;
    if (!o.Check(&why)) throw tk::UsageError(why);

    app.report().AddInput(input);
    if (!compare.empty()) app.report().AddInput(compare);
    const fs::path compare_path = compare;
    tk::core::StageTimer timer(app.report(), "profiles");
    ProfilesResult res;
    if (in_memory) {
      const tk::io::PointCloud cloud = tk::io::ReadPointCloud(input);
      std::optional<tk::io::PointCloud> cloud_b;
      if (!compare.empty()) cloud_b = tk::io::ReadPointCloud(compare);
      res = RunProfiles(cloud, input, o, cloud_b ? &*cloud_b : nullptr, compare, app.progress());
    } else {
      res = RunProfilesFile(input, o, compare.empty() ? nullptr : &compare_path, app.progress());
    }
    timer.Stop();
    for (const auto& w : res.warnings) {
      tk::core::LogWarning(w);
      app.report().AddWarning(w);
    }
    nlohmann::json results = ProfilesJson(res, o);
    app.report().results() = results;
    if (!output_dir.empty()) {
      tk::core::AtomicDirectory dir(output_dir);
      const fs::path d = dir.path();
      WriteProfilesFolder(d, res, results, {plots, plot_chainages});
      dir.Commit();
      app.report().AddOutput(output_dir);
    }
    app.FinishReport();
    const auto& acc = results["accuracy"];
    tk::core::LogInfo(std::to_string(res.sections.size()) + " sections over " +
                      std::to_string(res.centreline.centreline.length()) + " m; RMSE raw " +
                      std::to_string(100 * acc["rmse_raw_mean_m"].get<double>()) + " cm, filtered " +
                      std::to_string(100 * acc["rmse_filtered_mean_m"].get<double>()) + " cm");
    return 0;
  });
}
