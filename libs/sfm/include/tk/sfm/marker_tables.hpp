// The two CSV files that put an sfm model into metres: the marker detections (`image,id,x,y`, one
// row an observation of a marker in an image) and the control points (`id,x,y,z`, the markers'
// known positions in the tunnel frame, metres). Both need their header line; extra columns after
// these are ignored. Errors (tk::Error) name the file and the line.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace tk::sfm {

// One marker observation: a row of the detections CSV.
struct MarkerObservation {
  std::string image;  // the image's name in the database
  std::string id;
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // COLMAP convention
};

// One known marker position: a row of the control-points CSV.
struct ControlPoint {
  std::string id;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // tunnel frame, metres
};

std::vector<MarkerObservation> ReadMarkerDetections(const std::filesystem::path& csv);
std::vector<ControlPoint> ReadControlPoints(const std::filesystem::path& csv);

}  // namespace tk::sfm
