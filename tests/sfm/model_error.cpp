// sfm_model_error MODEL_DIR [CENTRES.csv]: what scripts/bench-sfm prints of a COLMAP sparse model,
// ours or COLMAP's, measured the same way for both: registered images, points, observations, mean
// track length (observations, and distinct images, per point), and with true camera centres (CSV name,x,y,z; names as in the model, or their
// file names) the centre error after a similarity alignment of the centres (Umeyama), RMS and max
// in the truth's units. One line of key=value pairs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "tk/core/error.hpp"
#include "tk/geometry/rigid3.hpp"
#include "tk/io/colmap_model.hpp"
#include "tk/io/text_table.hpp"

namespace {

std::string FileName(const std::string& name) { return std::filesystem::path(name).filename().string(); }

std::map<std::string, Eigen::Vector3d> ReadCentres(const std::filesystem::path& path) {
  std::map<std::string, Eigen::Vector3d> centres;
  for (const auto& row : tk::io::ReadCsvWithHeader(path, {"name", "x", "y", "z"})) {
    const std::string where = path.string() + ":" + std::to_string(row.line);
    centres[row.fields[0]] = Eigen::Vector3d(tk::io::TableNumber(row.fields[1], where),
                                             tk::io::TableNumber(row.fields[2], where),
                                             tk::io::TableNumber(row.fields[3], where));
  }
  return centres;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::fprintf(stderr, "usage: sfm_model_error MODEL_DIR [CENTRES.csv]\n");
    return 2;
  }
  try {
    const tk::io::ColmapModel model = tk::io::ReadColmapModel(argv[1]);
    // COLMAP can merge two keypoints of one image into a point (its track merging): the track
    // length counts both, the distinct-image length one.
    std::size_t distinct = 0;
    for (const auto& [id, point] : model.points3D) {
      std::set<std::uint32_t> images;
      for (const auto& element : point.track) images.insert(element.image_id);
      distinct += images.size();
    }
    std::printf("images=%zu points=%zu observations=%zu track_length=%.4f track_images=%.4f",
                model.images.size(), model.points3D.size(), model.NumObservations(),
                model.MeanTrackLength(),
                model.points3D.empty() ? 0.0 : static_cast<double>(distinct) / static_cast<double>(model.points3D.size()));
    if (argc == 3) {
      const auto truth = ReadCentres(argv[2]);
      std::map<std::string, Eigen::Vector3d> by_file_name;
      for (const auto& [name, c] : truth) by_file_name[FileName(name)] = c;
      std::vector<Eigen::Vector3d> in_model, in_truth;
      for (const auto& [id, image] : model.images) {
        const Eigen::Vector3d* centre = nullptr;
        if (auto it = truth.find(image.name); it != truth.end()) centre = &it->second;
        if (auto it = by_file_name.find(FileName(image.name)); !centre && it != by_file_name.end()) {
          centre = &it->second;
        }
        if (!centre) {
          throw tk::Error(std::string(argv[2]) + ": no true centre for image '" + image.name + "'");
        }
        in_model.push_back(tk::geometry::CameraCenterInWorld(image.cam_from_world));
        in_truth.push_back(*centre);
      }
      const tk::geometry::Sim3d truth_from_model = tk::geometry::EstimateSim3d(in_model, in_truth);
      double sum_sq = 0.0, max_error = 0.0;
      for (std::size_t i = 0; i < in_model.size(); ++i) {
        const double e = (truth_from_model * in_model[i] - in_truth[i]).norm();
        sum_sq += e * e;
        max_error = std::max(max_error, e);
      }
      std::printf(" centre_rms=%.6g centre_max=%.6g aligned=%zu",
                  std::sqrt(sum_sq / static_cast<double>(in_model.size())), max_error, in_model.size());
    }
    std::printf("\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sfm_model_error: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
