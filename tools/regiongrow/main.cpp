// regiongrow: planes and feature objects of a roadway cloud by entropy-tuned region growing
// ([roadway-twin] §2.3-2.4). docs/regiongrow.md
#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/fusion/regiongrow.hpp"

int main(int argc, char** argv) {
  return tk::core::RunTool("regiongrow", [&] {
    tk::core::ToolApp app("regiongrow",
                          "Region growing on PCA normals with the normal-angle threshold that minimises the\n"
                          "weighted total entropy; regions with entropy >= 0.3 are feature objects (ducts),\n"
                          "each meshed by scattered-point interpolation.\n"
                          "  regiongrow segment/segmented.ply -o regions/ [--image image.png --camera camera.yml\n"
                          "             --segment segment/segment.json]");
    tk::fusion::RegionGrowOptions o;
    tk::fusion::RegionGrowInputs in;
    std::string output;
    auto& cli = app.cli();
    cli.add_option("cloud", in.cloud, "Point cloud (PLY, LAS, PCD, XYZ)")->required();
    cli.add_option("-o,--output", output, "Output folder (regions.ply, features.ply, entropy.png, projection.png)")->required();
    cli.add_option("-k,--neighbours", o.normal_neighbours, "Neighbours of the PCA normals (paper: 50)")->capture_default_str();
    cli.add_option("--grow-neighbours", o.grow_neighbours, "Neighbours tested while growing (PCL's default: 30)")->capture_default_str();
    cli.add_option("--angle", o.angle_deg, "Normal-angle threshold [deg]; 0 = minimise the weighted total entropy")->capture_default_str();
    cli.add_option("--min-angle", o.min_angle_deg, "Entropy search: smallest threshold [deg]")->capture_default_str();
    cli.add_option("--max-angle", o.max_angle_deg, "Entropy search: largest threshold [deg]")->capture_default_str();
    cli.add_option("--orientation-bins", o.orientation_bins, "Entropy search: orientation cells per cube-map face side")->capture_default_str();
    cli.add_option("--max-seed-curvature", o.max_seed_curvature, "Only points up to this curvature keep growing (1 = all)")->capture_default_str();
    cli.add_option("--min-region", o.min_region_points, "Smaller regions stay unlabelled")->capture_default_str();
    cli.add_option("--entropy-bin", o.entropy_bin_deg, "Region entropy: angle bin [deg]")->capture_default_str();
    cli.add_option("--feature-entropy", o.feature_entropy, "Regions with entropy >= this are feature objects (paper: 0.3)")->capture_default_str();
    bool no_merge = false;
    cli.add_flag("--no-merge", no_merge, "Keep the grown regions as they are (no plane merging)");
    cli.add_option("--plane-min", o.plane_min_points, "Plane merging: flat regions of at least this many points are planes")->capture_default_str();
    cli.add_option("--plane-sigmas", o.plane_sigmas, "Plane merging: points within this many robust sigmas of a plane join it")->capture_default_str();
    cli.add_option("--plane-distance", o.plane_distance_m, "Plane merging: ... or within this distance of it [m]")->capture_default_str();
    cli.add_option("--grid", o.grid_m, "Feature surface grid step [m]")->capture_default_str();
    cli.add_option("--image", in.image, "Photo to draw the feature surfaces on (with --camera, --segment)");
    cli.add_option("--camera", in.intrinsics, "Its intrinsics (OpenCV YAML)");
    cli.add_option("--segment", in.segment, "fuse segment's segment.json (camera pose in the cloud's frame)");
    if (!app.Parse(argc, argv)) return 0;
    o.merge_planes = !no_merge;
    app.report().AddInput(in.cloud);
    const nlohmann::json results = tk::fusion::RunRegionGrow(in, o, output, app.progress());
    app.report().AddOutput(output);
    app.report().results() = results;
    app.FinishReport();
    tk::core::LogInfo("regiongrow: threshold " + std::to_string(results["angle_threshold_deg"].get<double>()) +
                      " deg, " + std::to_string(results["regions"].get<int>()) + " regions, " +
                      std::to_string(results["feature_objects"].size()) + " feature objects");
    return 0;
  });
}
