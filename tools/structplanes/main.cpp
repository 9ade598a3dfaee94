// structplanes: discontinuity sets of a tunnel face ([face-blasting] §3.2.1, eq. 2-4). docs/structplanes.md
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <cctype>
#include <filesystem>
#include <sstream>

#include "tk/core/atomic_file.hpp"
#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/core/random.hpp"
#include "tk/io/ply.hpp"
#include "tk/io/point_cloud_io.hpp"
#include "tk/report/figures.hpp"
#include "tk/rockmass/discontinuity_sets.hpp"
#include "tk/rockmass/mesh_selection.hpp"
#include "tk/rockmass/structplanes_run.hpp"

namespace {

using tk::rockmass::SetLabel;
using tk::rockmass::StructPlanesResult;

// The equal-area stereonet of the element poles, weighted by area, with the set means.
void WriteStereonet(const std::string& png, const std::string& title, const std::vector<double>& areas,
                    const StructPlanesResult& result) {
  tk::report::Stereonet net;
  net.title = title;
  for (std::size_t i = 0; i < areas.size(); ++i) {
    if (areas[i] <= 0) continue;
    net.poles.push_back(tk::geometry::NormalFromOrientation(result.face_orientation[i]));
    net.weights.push_back(areas[i]);
    net.pole_set.push_back(result.face_set[i]);
  }
  for (const auto& s : result.sets) net.sets.push_back({tk::geometry::NormalFromOrientation(s.mean), SetLabel(s)});
  tk::report::WriteStereonetPng(png, net);
}

void Warn(tk::core::ToolApp& app, const std::string& w) {
  tk::core::LogWarning(w);
  app.report().AddWarning(w);
}

// structplanes on a point cloud: elements with estimated normals (cloud_elements.hpp), the same
// clustering, and the outputs per point.
void RunOnCloud(const std::string& input, const tk::io::PointCloud& cloud,
                const tk::rockmass::CloudElementOptions& cloud_options, tk::rockmass::StructPlaneOptions options,
                bool patch_angle_given, const tk::geometry::LevelFrame& frame, const std::string& method,
                const std::string& elements, const std::string& output, const std::string& csv,
                const std::string& stereonet_png, tk::core::ToolApp& app) {
  if (cloud.empty()) throw tk::Error(input + ": the cloud has no points");
  std::vector<Eigen::Vector3d> points(cloud.positions.begin(), cloud.positions.end());
  auto el = tk::rockmass::ComputeCloudElements(points, cloud_options, input);
  if (cloud.has_normals()) {
    el.warnings.push_back("the cloud's own normals are not used (normals estimated from the points replace them)");
  }
  for (const auto& w : el.warnings) Warn(app, input + ": " + w);
  if (!patch_angle_given) options.patches.max_angle_deg = tk::rockmass::DefaultPatchAngleDeg(el.normal_noise_deg);
  if (!frame.georeferenced) Warn(app, "angles are relative to the cloud axes (--frame model)");
  tk::core::Rng rng(app.common().seed);
  const StructPlanesResult result = tk::rockmass::AnalyseDiscontinuities(el, frame, options, nullptr, rng);
  auto results = tk::rockmass::StructPlanesResultsJson(result, frame, method, elements);
  results["input"] = "point_cloud";
  results["cloud"] = {{"points", cloud.size()},
                      {"duplicates", el.duplicates},
                      {"spacing_m", el.spacing_m},
                      {"normal_radius_m", el.radius_m},
                      {"normal_k", el.k},
                      {"normal_estimator", tk::rockmass::NormalEstimatorName(cloud_options.estimator)},
                      {"orientation", tk::rockmass::NormalOrientationName(cloud_options.orientation)},
                      {"noise_m", el.noise_m},
                      {"normal_noise_deg", el.normal_noise_deg},
                      {"patch_angle_deg", options.patches.max_angle_deg},
                      {"rim_rings", options.patches.rim_rings},
                      {"patch_angle_from_noise", !patch_angle_given}};
  app.report().results() = results;
  tk::core::LogInfo("point spacing " + std::to_string(el.spacing_m) + " m, normal radius " +
                    std::to_string(el.radius_m) + " m, noise " + std::to_string(el.noise_m) + " m, patch angle " +
                    std::to_string(options.patches.max_angle_deg) + " deg");
  if (!output.empty()) {
    tk::io::WritePointCloud(output, tk::rockmass::SetsCloud(cloud, el, result));
    app.report().AddOutput(output);
  }
  if (!csv.empty()) {
    tk::rockmass::WriteSetsCsv(csv, result);
    app.report().AddOutput(csv);
  }
  if (!stereonet_png.empty()) {
    WriteStereonet(stereonet_png, "Point poles and discontinuity sets", el.measures.face_areas, result);
    app.report().AddOutput(stereonet_png);
  }
  app.FinishReport();
  for (const auto& s : result.sets) tk::core::LogInfo(SetLabel(s));
}

}  // namespace

int main(int argc, char** argv) {
  return tk::core::RunTool("structplanes", [&] {
    tk::core::ToolApp app(
        "structplanes",
        "Discontinuity (joint) sets of a tunnel-face mesh or point cloud ([face-blasting] §3.2.1): facet\n"
        "poles (triangles or cloud points with estimated normals) clustered\n"
        "on the sphere, per set Fisher mean dip / dip direction, area proportion P_j = A_j / A\n"
        "(eq. 3), face zone, and overlap O_j with the high-curvature region (eq. 4).\n"
        "  structplanes face.ply --frame enu --high-mask face_curvature.ply -o sets.ply \\\n"
        "               --csv sets.csv --stereonet-png net.png --report structplanes.json");
    tk::rockmass::StructPlaneOptions options;
    auto& co = options.clustering;
    std::string input, output, csv, stereonet_png, face_png, mask_path, method = "isodata", only,
                elements = "patches";
    std::vector<double> out_dir, viewpoint;
    tk::rockmass::FrameChoice frame_args;
    tk::rockmass::CloudElementOptions cloud_options;
    std::string orient = "away", normals = "robust", columns;
    bool patch_angle_given = false;
    auto& cli = app.cli();
    cli.add_option("input", input,
                   "Face mesh (PLY with faces) or point cloud (PLY without faces, LAS, PCD, XYZ/CSV text)")
        ->required();
    cli.add_option("--normals", normals,
                   "Cloud normals: robust (the plane of the majority of the neighbours through the point: "
                   "sharp at joint edges) or pca (all the neighbours: tilts within a radius of every edge)")
        ->capture_default_str();
    cli.add_option("--normal-radius", cloud_options.radius_m,
                   "Cloud: neighbourhood radius for the normals [m] (0: 3 x the measured point spacing "
                   "with robust normals, 1.75 x with pca)")
        ->capture_default_str();
    cli.add_option("--normal-k", cloud_options.k, "Cloud: k nearest neighbours for the normals instead of a radius")
        ->capture_default_str();
    cli.add_option("--orient", orient,
                   "Cloud normals: away (from the rock, along --out-direction or the dominant normal), "
                   "viewpoint (towards --viewpoint), mst (propagated over a spanning tree)")
        ->capture_default_str();
    cli.add_option("--viewpoint", viewpoint, "Cloud: sensor position x,y,z for --orient viewpoint")->delimiter(',');
    cli.add_option("--columns", columns, "XYZ/CSV input columns, e.g. x,y,z,red,green,blue");
    cli.add_option("-o,--output", output,
                   "Output PLY: the mesh with per-face `set_id`, `dip`, `dip_direction` and the "
                   "normal-to-HSV colour of Figure 10 (red green blue)");
    cli.add_option("--up", frame_args.up, "Up direction in mesh coordinates (x,y,z)")
        ->delimiter(',')
        ->expected(3);
    cli.add_option("--north", frame_args.north, "North direction in mesh coordinates (x,y,z)")
        ->delimiter(',')
        ->expected(3);
    cli.add_option("--tunnel-azimuth", frame_args.tunnel_azimuth_deg,
                   "Azimuth of the drive direction [deg from north]; mesh z up, y along the drive");
    cli.add_option("--frame", frame_args.frame,
                   "enu: mesh is x east, y north, z up; model: angles relative to the mesh axes");
    cli.add_option("--elements", elements,
                   "patches: cluster planar patches grown over the mesh (joint surfaces are large "
                   "planar patches; rough fracture breaks into small ones = noise); triangles: "
                   "every triangle on its own, as the paper (on a noisy mesh each with its normal "
                   "averaged over a neighbourhood sized from the measured normal noise)")
        ->capture_default_str();
    cli.add_option("--patch-angle", options.patches.max_angle_deg,
                   "patches: a face joins when its normal is this close to the patch's [deg]")
        ->capture_default_str();
    cli.add_option("--patch-distance", options.patches.max_distance_m,
                   "patches: ... and its centroid this close to the patch plane [m]; a patch whose "
                   "relief exceeds 0.2 x this has less say in its set's mean and spread; triangles: "
                   "a triangle whose neighbourhood (2 x this) has a relief over 0.001 x this has less say")
        ->capture_default_str();
    cli.add_option("--min-patch-area", options.patches.min_area_m2,
                   "patches: smaller patches are noise [m^2]")
        ->capture_default_str();
    cli.add_option("--rim-rings", options.patches.rim_rings,
                   "patches: then elements left out join the neighbouring patch whose plane they "
                   "lie on, whatever their normal, for this many rings (a cloud's PCA normals "
                   "tilt at every rim; 0 = none)")
        ->capture_default_str();
    cli.add_option("--method", method, "isodata | kmeans | density")->capture_default_str();
    cli.add_option("--initial-sets", co.initial_clusters, "ISODATA start / k-means k")
        ->capture_default_str();
    cli.add_option("--max-sets", co.max_clusters, "ISODATA / density: at most this many sets")
        ->capture_default_str();
    cli.add_option("--split-spread", co.split_spread_deg,
                   "ISODATA: split a set whose RMS angle exceeds this [deg]")
        ->capture_default_str();
    cli.add_option("--merge-angle", co.merge_angle_deg, "Merge sets closer than this [deg]")
        ->capture_default_str();
    cli.add_option("--min-set-share", co.min_cluster_share,
                   "Discard sets holding less of the area than this [0-1]")
        ->capture_default_str();
    cli.add_option("--noise-angle", co.noise_angle_deg,
                   "Facets farther than this from every set mean are noise [deg]")
        ->capture_default_str();
    cli.add_option("--bandwidth", co.bandwidth_deg, "density: kernel width on the sphere [deg]")
        ->capture_default_str();
    cli.add_option("--min-peak-density", co.min_peak_density,
                   "density: a peak must exceed this x the uniform density")
        ->capture_default_str();
    cli.add_option("--max-iterations", co.max_iterations, "ISODATA / k-means iterations")
        ->capture_default_str();
    cli.add_flag("--uniform-background", co.uniform_background,
                 "isodata / density: a uniform component in the likelihood relabelling labels noise "
                 "the facets near a set that it explains better (off by default: on noisy meshes' "
                 "triangles it takes set area)");
    cli.add_option("--out-direction", out_dir,
                   "Direction out of the rock, towards the tunnel (x,y,z); default: mean normal")
        ->delimiter(',')
        ->expected(3);
    cli.add_option("--high-mask", mask_path,
                   "PLY from `curvature -o` on the same mesh: its per-face `high` gives eq. 4");
    cli.add_option("--only", only,
                   "Analyse only the faces whose per-face FIELD equals VALUE (FIELD=VALUE, e.g. "
                   "region=0); give --high-mask for the same selection");
    cli.add_option("--csv", csv, "Write the table of sets as CSV");
    cli.add_option("--stereonet-png", stereonet_png, "Write the equal-area stereonet as PNG");
    cli.add_option("--face-png", face_png, "Write the face coloured by set as PNG (Figure 11)");
    if (!app.Parse(argc, argv)) return 0;

    std::string why;
    co.method = tk::rockmass::ClusterMethodFromName(method);
    if (elements == "patches") {
      options.elements = tk::rockmass::PlaneElements::kPatches;
    } else if (elements == "triangles") {
      options.elements = tk::rockmass::PlaneElements::kTriangles;
    } else {
      throw tk::UsageError("--elements must be patches or triangles");
    }
    if (out_dir.size() == 3) options.out_direction_model = {out_dir[0], out_dir[1], out_dir[2]};
    patch_angle_given = cli.count("--patch-angle") > 0;
    cloud_options.orientation = tk::rockmass::NormalOrientationFromName(orient);
    cloud_options.estimator = tk::rockmass::NormalEstimatorFromName(normals);
    cloud_options.seed = app.common().seed;
    if (cloud_options.orientation == tk::rockmass::NormalOrientation::kViewpoint) {
      if (viewpoint.size() != 3) throw tk::UsageError("--orient viewpoint needs --viewpoint x,y,z");
      cloud_options.viewpoint = {viewpoint[0], viewpoint[1], viewpoint[2]};
    }
    cloud_options.out_direction = options.out_direction_model;
    if (!cloud_options.Check(&why)) throw tk::UsageError(why);
    if (!options.Check(&why)) throw tk::UsageError(why);
    const auto frame = tk::rockmass::ResolveLevelFrame(frame_args);

    std::vector<std::string> notes;
    std::string ext = std::filesystem::path(input).extension().string();
    for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    tk::io::TriangleMesh mesh;
    if (ext == ".ply") {
      mesh = tk::io::ReadPlyMesh(input, &notes);
    } else {
      tk::io::PointCloudReadOptions read;
      std::stringstream cs(columns);
      for (std::string c; std::getline(cs, c, ',');) read.xyz.columns.push_back(c);
      mesh.vertices = tk::io::ReadPointCloud(input, read);
    }
    app.report().AddInput(input);
    for (const auto& n : notes) app.report().AddWarning(input + ": " + n);
    if (!only.empty()) {
      const auto [field, value] = tk::rockmass::ParseFaceSelection(only);
      mesh = tk::rockmass::SelectFaces(mesh, field, value, input);
    }
    if (mesh.faces.empty()) {
      if (!face_png.empty()) throw tk::UsageError("--face-png needs a mesh; the input is a point cloud");
      if (!mask_path.empty()) throw tk::UsageError("--high-mask needs a mesh; the input is a point cloud");
      RunOnCloud(input, mesh.vertices, cloud_options, options, patch_angle_given, frame, method, elements,
                 output, csv, stereonet_png, app);
      return 0;
    }
    std::vector<unsigned char> mask;
    if (!mask_path.empty()) {
      mask = tk::rockmass::ReadHighMask(mask_path, mesh.faces.size());
      app.report().AddInput(mask_path);
    }
    const auto measures = tk::rockmass::ComputeMeshMeasures(mesh);
    if (measures.degenerate_faces > 0) {
      Warn(app, std::to_string(measures.degenerate_faces) + " degenerate (zero-area) faces are labelled noise");
    }
    if (!frame.georeferenced) Warn(app, "angles are relative to the mesh axes (--frame model)");
    tk::core::Rng rng(app.common().seed);
    const StructPlanesResult result = tk::rockmass::AnalyseDiscontinuities(
        mesh, measures, frame, options, mask.empty() ? nullptr : &mask, rng);
    app.report().results() = tk::rockmass::StructPlanesResultsJson(result, frame, method, elements);
    if (result.normal_smoothing_radius_m > 0) {
      tk::core::LogInfo("triangle normal noise " + std::to_string(result.triangle_normal_noise_deg) +
                        " deg: normals averaged over " + std::to_string(result.normal_smoothing_radius_m) + " m");
    }

    if (!output.empty()) {
      tk::rockmass::AddSetFaceFields(result, &mesh);
      tk::io::WritePlyMesh(output, mesh);
      app.report().AddOutput(output);
    }
    if (!csv.empty()) {
      tk::rockmass::WriteSetsCsv(csv, result);
      app.report().AddOutput(csv);
    }
    if (!stereonet_png.empty()) {
      WriteStereonet(stereonet_png, "Facet poles and discontinuity sets", measures.face_areas, result);
      app.report().AddOutput(stereonet_png);
    }
    if (!face_png.empty()) {
      tk::report::FaceView view;
      view.title = "Discontinuity sets (seen from the tunnel)";
      const tk::rockmass::FaceAxes axes = tk::rockmass::FaceAxesSeenFromTunnel(
          measures, frame.enu_from_model.transpose() * Eigen::Vector3d::UnitZ(),
          result.out_direction_model);
      view.right = axes.right;
      view.up = axes.up;
      for (std::size_t f = 0; f < mesh.faces.size(); ++f) {
        view.face_colours.push_back(tk::report::CategoryColour(result.face_set[f]));
      }
      for (const auto& s : result.sets) view.legend.emplace_back(SetLabel(s), tk::report::CategoryColour(s.id));
      view.legend.emplace_back("noise", tk::report::CategoryColour(-1));
      tk::report::WriteFaceViewPng(face_png, mesh, view);
      app.report().AddOutput(face_png);
    }
    app.FinishReport();
    for (const auto& s : result.sets) tk::core::LogInfo(SetLabel(s));
    return 0;
  });
}
