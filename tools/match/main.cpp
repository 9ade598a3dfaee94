// match: SIFT + kd-tree/BBF matching + ratio test + RANSAC into a COLMAP database
// ([face-blasting] §2.4, Table 2). docs/match.md
#include <iostream>
#include <nlohmann/json.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/cli.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/photo/match.hpp"
#include "tk/photo/match_truth.hpp"

int main(int argc, char** argv) {
  return tk::core::RunTool("match", [&] {
    tk::core::ToolApp app(
        "match",
        "SIFT features (§2.4.1), nearest neighbours by kd-tree / best-bin-first search with\n"
        "Lowe's ratio test (§2.4.2), RANSAC verification (§2.4.3) with Table 2's statistics per\n"
        "pair, written as a COLMAP 3.8 database that `colmap mapper` reconstructs from.\n"
        "  match photos/ -o matches.db --sequential 3 --report match.json --csv pairs.csv\n"
        "  match photos/ -o m.db --camera camera.yml --draw-pair a.jpg,b.jpg --draw-png ab.png");
    tk::photo::MatchRunOptions o;
    std::vector<std::string> inputs;
    std::string output, search = "brute", camera, pair_list, csv, draw_pair, draw_png;
    int sequential = 0;
    bool no_cross = false;
    auto& cli = app.cli();
    cli.add_option("images", inputs, "Images, or folders of them (sorted by name; names in the "
                                     "database are relative to their folder)")
;
    cli.add_option("-o,--output", output, "COLMAP database to write (replaced atomically)");
    std::string inspect, truth, ratio_on = "angle", select = "largest-scale";
    double truth_px = 2.0;
    cli.add_option("--inspect", inspect,
                   "Print a JSON summary (images, keypoints, inliers per pair) of any COLMAP "
                   "database, ours or COLMAP's, to stdout, and do nothing else");
    cli.add_option("--truth", truth,
                   "With --inspect: also check the verified matches against a `synth face` "
                   "directory (true cameras + mesh): the share within --truth-px of the truth");
    cli.add_option("--truth-px", truth_px, "With --truth: tolerance [px]")->capture_default_str();
    cli.add_option("--max-features", o.features.max_features,
                   "SIFT detections kept per image (with --max-orientations 0: keypoints)")
        ->capture_default_str();
    cli.add_option("--weak-budget", o.features.weak_budget,
                   "Detections weaker than --strong-contrast are kept only while the image has "
                   "fewer than this many in all (--max-features for one budget)")
        ->capture_default_str();
    cli.add_option("--strong-contrast", o.features.strong_contrast_threshold,
                   "The contrast above which a detection counts as strong (see --weak-budget)")
        ->capture_default_str();
    cli.add_option("--select", select,
                   "Which detections --max-features keeps: strongest (DoG response) or "
                   "largest-scale (COLMAP's rule)")
        ->check(CLI::IsMember({"strongest", "largest-scale"}))
        ->capture_default_str();
    cli.add_option("--max-orientations", o.features.max_orientations,
                   "0: --max-features counts keypoints (every orientation is one); N: it counts "
                   "detections, each described at up to N orientations (COLMAP: 2)")
        ->capture_default_str();
    cli.add_option("--contrast-threshold", o.features.contrast_threshold,
                   "cv::SIFT contrast threshold")
        ->capture_default_str();
    cli.add_option("--edge-threshold", o.features.edge_threshold, "cv::SIFT edge threshold")
        ->capture_default_str();
    cli.add_option("--octave-layers", o.features.octave_layers, "cv::SIFT layers per octave")
        ->capture_default_str();
    // CLI11 writes "--no-root-sift{false}" (the value the negation sets), which reads like an
    // "off" default: the text says the default.
    cli.add_flag("--root-sift,!--no-root-sift", o.features.root_sift,
                 "RootSIFT descriptors (Arandjelovic 2012; COLMAP's default; on unless "
                 "--no-root-sift), or plain SIFT");
    std::pair<double, double> pooling_sizes{o.features.pooling_min_scale, o.features.pooling_max_scale};
    cli.add_option("--domain-pooling", o.features.pooling_scales,
                   "Describe each keypoint at this many window sizes, evenly over --pooling-sizes, "
                   "and average them (DSP-SIFT, Dong and Soatto 2015; COLMAP's "
                   "domain_size_pooling uses 10 from 1/6 to 3); 0: off")
        ->capture_default_str();
    cli.add_option("--pooling-sizes", pooling_sizes,
                   "With --domain-pooling: the smallest and largest window, times the keypoint's")
        ->default_str("[" + CLI::detail::to_string(pooling_sizes.first) + "," +
                      CLI::detail::to_string(pooling_sizes.second) + "]");
    cli.add_option("--max-image-size", o.features.max_image_size_px,
                   "Downscale images to this longer side [px] for extraction (0 = full size; "
                   "keypoints are stored in full-size pixels)")
        ->capture_default_str();
    cli.add_option("--search", search,
                   "brute (exact), kdtree (exact single kd-tree), bbf (randomized kd-trees, "
                   "best-bin-first with --checks; §2.4.2)")
        ->check(CLI::IsMember({"brute", "kdtree", "bbf"}))
        ->capture_default_str();
    cli.add_option("--trees", o.matching.trees, "bbf: randomized kd-trees")->capture_default_str();
    cli.add_option("--checks", o.matching.checks, "bbf: maximum leaves checked per query")
        ->capture_default_str();
    cli.add_option("--ratio", o.matching.ratio,
                   "Lowe's ratio d1/d2 below which a match is kept (COLMAP's 0.8; [face-blasting] "
                   "gives no value)")
        ->capture_default_str();
    cli.add_option("--ratio-on", ratio_on,
                   "angle: the ratio of descriptor angles (COLMAP's); l2: of L2 distances (Lowe's)")
        ->check(CLI::IsMember({"angle", "l2"}))
        ->capture_default_str();
    cli.add_flag("--guided", o.matching.guided,
                 "Guided matching: match again among keypoints that satisfy the verified F/E "
                 "within --guided-max-error (COLMAP's guided_matching, off there too)");
    cli.add_option("--guided-max-error", o.matching.guided_max_error_px,
                   "Guided matching: candidates within this Sampson distance [px] of the "
                   "verified epipolar geometry")
        ->capture_default_str();
    cli.add_flag("--no-cross-check", no_cross, "Skip the mutual nearest-neighbour check");
    cli.add_option("--max-distance", o.matching.max_distance,
                   "Reject matches farther than this (descriptor L2 / 512; 0 = off; COLMAP 0.7)")
        ->capture_default_str();
    cli.add_option("--max-error", o.verify.max_error_px,
                   "RANSAC threshold [px] (epipolar distance; COLMAP's 4)")
        ->capture_default_str();
    cli.add_option("--confidence", o.verify.confidence, "RANSAC confidence")->capture_default_str();
    cli.add_option("--max-iterations", o.verify.max_iterations, "RANSAC iterations at most")
        ->capture_default_str();
    cli.add_option("--min-inliers", o.verify.min_inliers,
                   "Fewer inliers: the pair is degenerate, no verified matches (COLMAP's 15)")
        ->capture_default_str();
    cli.add_option("--planar-ratio", o.verify.planar_ratio,
                   "H inliers / F (or E) inliers above this: planar pair (COLMAP's 0.8)")
        ->capture_default_str();
    cli.add_option("--camera", camera,
                   "Calibrated camera (calibrate's camera.yml): one shared OPENCV camera, "
                   "essential-matrix RANSAC and relative poses");
    cli.add_option("--sequential", sequential,
                   "Match each image with the next N (ordered stations) instead of all pairs");
    cli.add_option("--pairs", pair_list, "Match only the pairs in this file: 'name1 name2' per line");
    cli.add_option("--csv", csv, "Write the per-pair table (Table 2) as CSV");
    cli.add_option("--draw-pair", draw_pair, "Draw the matches of this pair: NAME1,NAME2");
    cli.add_option("--draw-png", draw_png,
                   "PNG for --draw-pair (default: beside the database, <db>.NAME1-NAME2.png)");
    if (!app.Parse(argc, argv)) return 0;
    if (!truth.empty() && inspect.empty()) throw tk::UsageError("--truth needs --inspect DB");
    if (!inspect.empty()) {
      auto j = nlohmann::json::parse(tk::photo::DatabaseSummaryJsonText(inspect));
      if (!truth.empty()) {
        j["truth"] = nlohmann::json::parse(tk::photo::TruthCheckJsonText(
            tk::photo::CheckMatchesAgainstTruth(inspect, truth, truth_px)));
      }
      std::cout << j.dump(1) << "\n";
      return 0;
    }
    if (inputs.empty()) throw tk::UsageError("no input images (see 'match --help')");
    if (output.empty()) throw tk::UsageError("-o is required");
    if (sequential > 0 && !pair_list.empty()) {
      throw tk::UsageError("--sequential and --pairs exclude each other");
    }
    o.matching.search = tk::photo::NeighbourSearchFromName(search);
    o.matching.cross_check = !no_cross;
    o.matching.ratio_metric = tk::photo::RatioMetricFromName(ratio_on);
    o.features.selection =
        select == "largest-scale" ? tk::photo::KeypointSelection::kScale : tk::photo::KeypointSelection::kResponse;
    if (sequential > 0) {
      o.pairs = tk::photo::PairMode::kSequential;
      o.sequential_window = sequential;
    } else if (cli.count("--sequential")) {
      throw tk::UsageError("--sequential must be >= 1");
    }
    if (!pair_list.empty()) {
      o.pairs = tk::photo::PairMode::kList;
      o.pair_list = pair_list;
    }
    o.seed = app.common().seed;
    o.features.pooling_min_scale = pooling_sizes.first;
    o.features.pooling_max_scale = pooling_sizes.second;
    std::string why;
    if (!o.Check(&why)) throw tk::UsageError(why);
    const auto images = tk::photo::ExpandImageInputs(inputs);
    const tk::photo::ImageInput* draw1 = nullptr;
    const tk::photo::ImageInput* draw2 = nullptr;
    if (!draw_pair.empty()) {
      const auto comma = draw_pair.find(',');
      if (comma == std::string::npos) throw tk::UsageError("--draw-pair needs NAME1,NAME2");
      const std::string a = draw_pair.substr(0, comma), b = draw_pair.substr(comma + 1);
      for (const auto& im : images) {
        if (im.name == a) draw1 = &im;
        if (im.name == b) draw2 = &im;
      }
      if (!draw1 || !draw2 || draw1 == draw2) {
        throw tk::UsageError("--draw-pair: '" + (!draw1 ? a : b) + "' is not an input image name "
                             "(or both names are the same)");
      }
      if (draw_png.empty()) {
        auto stem = std::filesystem::path(output);
        stem.replace_extension();
        draw_png = stem.string() + "." + std::filesystem::path(a).stem().string() + "-" +
                   std::filesystem::path(b).stem().string() + ".png";
      }
    }
    if (!camera.empty()) {
      o.camera = tk::io::ReadCameraYaml(camera);
      app.report().AddInput(camera);
    }
    for (const auto& im : images) app.report().AddInput(im.path);
    const auto run = tk::photo::RunMatch(o, images, output, app.progress());
    for (const auto& w : run.warnings) {
      tk::core::LogWarning(w);
      app.report().AddWarning(w);
    }
    app.report().AddOutput(output);
    app.report().AddStage("features", run.seconds_features);
    app.report().AddStage("matching", run.seconds_matching);
    app.report().results() = nlohmann::json::parse(tk::photo::MatchResultsJsonText(run, o));
    if (!csv.empty()) {
      const std::string table = tk::photo::MatchPairsCsv(run);
      tk::core::WriteFileAtomically(csv, [&](std::ostream& out) { out << table; });
      app.report().AddOutput(csv);
    }
    if (draw1) {
      tk::photo::WriteMatchPairPng(draw_png, output, *draw1, *draw2);
      app.report().AddOutput(draw_png);
    }
    app.FinishReport();
    long inliers = 0;
    int verified = 0;
    for (const auto& p : run.pairs) {
      inliers += p.inliers;
      verified += p.inliers > 0;
    }
    tk::core::LogInfo(std::to_string(images.size()) + " images, " + std::to_string(verified) + "/" +
                      std::to_string(run.pairs.size()) + " pairs verified, " +
                      std::to_string(inliers) + " inlier matches -> " + output);
    return 0;
  });
}
