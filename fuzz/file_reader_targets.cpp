// The fuzz targets for the readers of a user's files other than point clouds: the bytes become one
// file (or, for a COLMAP model, three files split at the line "@@FILE@@") and go to the reader.
// Used by the libFuzzer drivers (file_reader_fuzzer.cpp) and by the seed and regression replay
// test of the normal build (tests/fuzz).
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "tk/core/error.hpp"

#include "file_reader_targets.hpp"

#include "colmap_database_target.hpp"

#include <stdexcept>
#include <nlohmann/json.hpp>

#include "tk/blasting/blast_design.hpp"
#include "tk/blasting/blast_rules.hpp"
#include "tk/core/cli.hpp"
#include "tk/fusion/rig.hpp"
#include "tk/fusion/twin.hpp"
#include "tk/io/camera_yaml.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/gltf.hpp"
#include "tk/rockmass/traces_output.hpp"
#include "tk/segmentation/model_file.hpp"
#include "tk/sfm/marker_tables.hpp"
#include "tk/tunnel/design.hpp"
#include "tk/tunnel/profiles_run.hpp"

namespace tk::fuzz {
namespace {

namespace fs = std::filesystem;

// A private scratch folder (RAM-backed where possible), removed at exit. Never destroyed itself:
// the exit handler still reads it after the static destructors ran.
const fs::path& ScratchDir() {
  static const fs::path* const dir = [] {
    const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    auto* d = new fs::path(base / ("tk-fuzz-" + std::to_string(::getpid())));
    fs::create_directories(*d);
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(ScratchDir(), ec);
    });
    return d;
  }();
  return *dir;
}

bool WriteFile(const fs::path& path, const std::uint8_t* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return true;
}

// Splits at lines "@@FILE@@" into at most `parts` pieces (missing pieces are empty).
std::vector<std::string> SplitFiles(const std::uint8_t* data, std::size_t size, std::size_t parts) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string sep = "@@FILE@@\n";
  std::vector<std::string> out;
  std::size_t at = 0;
  while (out.size() + 1 < parts) {
    const std::size_t hit = text.find(sep, at);
    if (hit == std::string::npos) break;
    out.push_back(text.substr(at, hit - at));
    at = hit + sep.size();
  }
  out.push_back(text.substr(std::min(at, text.size())));
  out.resize(parts);
  return out;
}

void WriteParts(const std::vector<std::string>& parts, const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    WriteFile(ScratchDir() / names[i], reinterpret_cast<const std::uint8_t*>(parts[i].data()),
              parts[i].size());
  }
}

}  // namespace

void RunFileReaderTarget(const std::string& target, const std::uint8_t* data, std::size_t size) {
  if (target == "colmap_text") {
    WriteParts(SplitFiles(data, size, 3), {"cameras.txt", "images.txt", "points3D.txt"});
    tk::io::ReadColmapModel(ScratchDir(), tk::io::ColmapFormat::kText);
    return;
  }
  if (target == "colmap_binary") {
    WriteParts(SplitFiles(data, size, 3), {"cameras.bin", "images.bin", "points3D.bin"});
    tk::io::ReadColmapModel(ScratchDir(), tk::io::ColmapFormat::kBinary);
    return;
  }
  if (target == "colmap_database") {
    RunColmapDatabaseTarget(ScratchDir() / "database.db", data, size);
    return;
  }
  if (target == "camera") {
    // The first byte picks the file name's extension; the content decides the syntax.
    if (size == 0) return;
    static const char* const kExt[] = {".yaml", ".json", ".xml"};
    const fs::path path = ScratchDir() / (std::string("camera") + kExt[data[0] % 3]);
    WriteFile(path, data + 1, size - 1);
    tk::io::ReadCameraYaml(path);
    return;
  }
  if (target == "config") {
    // A tool's option set of every kind, read from --config.
    const fs::path path = ScratchDir() / "config.json";
    WriteFile(path, data, size);
    tk::core::ToolApp app("fuzz", "--config reader");
    int count = 0;
    double length = 0;
    std::string name;
    std::vector<double> box;
    bool flag = false;
    app.cli().add_option("--count", count, "an integer");
    app.cli().add_option("--length", length, "a number");
    app.cli().add_option("--name", name, "a string");
    app.cli().add_option("--box", box, "numbers")->expected(6);
    app.cli().add_flag("--flag", flag, "a flag");
    CLI::App* sub = app.cli().add_subcommand("sub", "a subcommand");
    sub->add_option("--depth", count, "an integer");
    std::string arg0 = "fuzz", arg1 = "--config", arg2 = path.string(), arg3 = "-q";
    char* argv[] = {arg0.data(), arg1.data(), arg2.data(), arg3.data(), nullptr};
    app.Parse(4, argv);
    return;
  }
  if (target == "design_polyline") {
    const fs::path path = ScratchDir() / "design.csv";
    WriteFile(path, data, size);
    tk::tunnel::ReadDesignPolyline(path);
    tk::tunnel::ReadDesignPolyline(path, Eigen::Vector2d(0.5, -0.25), 0.001);
    return;
  }
  if (target == "design_json") {
    // The JSON may name a polyline file: design.csv beside it holds a fixed valid profile.
    static const std::string kPolyline = "-2 0\n2 0\n2 3\n0 4\n-2 3\n";
    WriteFile(ScratchDir() / "design.csv", reinterpret_cast<const std::uint8_t*>(kPolyline.data()),
              kPolyline.size());
    const fs::path path = ScratchDir() / "design.json";
    WriteFile(path, data, size);
    tk::tunnel::ReadDesignJson(path);
    return;
  }
  if (target == "alignment") {
    const fs::path path = ScratchDir() / "alignment.csv";
    WriteFile(path, data, size);
    tk::tunnel::ReadPolyline3d(path);
    return;
  }
  if (target == "blast_design") {
    tk::blasting::ParseDesign(std::string(reinterpret_cast<const char*>(data), size), "design.json");
    return;
  }
  if (target == "blast_rules") {
    tk::blasting::ParseRules(std::string(reinterpret_cast<const char*>(data), size), "rules.json");
    return;
  }
  if (target == "rig") {
    const fs::path path = ScratchDir() / "rig.json";
    WriteFile(path, data, size);
    try {
      tk::fusion::ReadRigid(path, "camera_from_lidar");
    } catch (const tk::Error&) {
    }
    try {
      tk::fusion::ReadNavigation(path);
    } catch (const tk::Error&) {
    }
    try {
      tk::fusion::ReadFaceCorners(path);
    } catch (const tk::Error&) {
    }
    const fs::path yaml = ScratchDir() / "camera.yaml";
    WriteFile(yaml, data, size);
    tk::fusion::ReadCamera(yaml);
    return;
  }
  if (target == "glb") {
    const fs::path path = ScratchDir() / "model.glb";
    WriteFile(path, data, size);
    tk::io::ReadGlb(path);
    return;
  }
  if (target == "traces") {
    const fs::path path = ScratchDir() / "traces.json";
    WriteFile(path, data, size);
    tk::rockmass::ReadTraceTruth(path, Eigen::Vector3d(1.0, 2.0, 3.0));
    return;
  }
  if (target == "sfm_markers") {
    // The first byte picks the table: even, marker detections; odd, control points.
    if (size == 0) return;
    const fs::path path = ScratchDir() / "markers.csv";
    WriteFile(path, data + 1, size - 1);
    if (data[0] % 2 == 0) {
      tk::sfm::ReadMarkerDetections(path);
    } else {
      tk::sfm::ReadControlPoints(path);
    }
    return;
  }
  if (target == "segment_model") {
    WriteFile(ScratchDir() / "model.json", data, size);
    tk::segmentation::ReadSegmentModel(ScratchDir());
    return;
  }
  if (target == "twin_orthoview") {
    // twin's reading of an orthoview folder: orthoview.json and the five views' images it names
    // (bytes only: twin embeds them undecoded).
    const fs::path dir = ScratchDir() / "ortho";
    fs::create_directories(dir);
    static const std::string kPng = "\x89PNG\r\n\x1a\n";
    for (const char* view : {"face", "roof", "floor", "left", "right"}) {
      WriteFile(dir / (std::string(view) + ".png"), reinterpret_cast<const std::uint8_t*>(kPng.data()), kPng.size());
    }
    WriteFile(dir / "orthoview.json", data, size);
    nlohmann::json summary;
    tk::fusion::BuildTwin({dir, {}}, &summary);
    return;
  }
  throw std::invalid_argument("no fuzz target " + target);
}

}  // namespace tk::fuzz
