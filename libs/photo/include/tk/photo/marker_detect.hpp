// Printed ArUco targets found in photographs (`sfm --detect-markers`, docs/sfm.md "Markers from
// pixels"): cv::aruco's detector finds each marker and its four corners, each corner is refined
// to sub-pixel accuracy with a window inside the marker's black border, then moved to the
// intersection of lines fitted to the marker's four outer edges (sub-pixel edge points along each
// whole side), and the marker's centre is the intersection of the two diagonals of the corners. For a planar square under a
// pinhole camera that is exactly the projection of the square's centre (a projective map keeps
// intersections), whatever the perspective; only lens distortion across the marker bends it.
// No OpenCV in this header.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "tk/io/aruco_dictionary.hpp"

namespace tk::photo {

struct MarkerDetection {
  std::string image;  // the image's name (as the match database and the detections CSV carry it)
  int id = 0;         // the marker's id in its dictionary
  // Pixels in COLMAP's convention (the top-left pixel's centre at (0.5, 0.5)).
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();
  std::array<Eigen::Vector2d, 4> corners{};  // refined; cv::aruco's order (clockwise from the
                                             // marker's top-left as printed)
};

// The markers of `dictionary` in one 8-bit grey image (row-major, `width` x `height`); `image`
// names them. A marker id found twice in one image (two printed copies) is dropped: its
// observations would be ambiguous.
std::vector<MarkerDetection> DetectArucoMarkers(const std::uint8_t* grey, int width, int height,
                                                const io::ArucoDictionary& dictionary,
                                                const std::string& image = "");

// The markers in the images `folder / name` for every name (read as grey), in the order of
// `names`, then by id. Throws tk::Error naming the file when an image cannot be read. Images
// are searched in parallel (tk::core::ThreadCount()).
std::vector<MarkerDetection> DetectArucoMarkersInImages(const std::filesystem::path& folder,
                                                        const std::vector<std::string>& names,
                                                        const io::ArucoDictionary& dictionary);

// The CSV `sfm --detections` reads: image,id,x,y (centres, COLMAP convention).
void WriteMarkerDetectionsCsv(const std::filesystem::path& path,
                              const std::vector<MarkerDetection>& detections);

}  // namespace tk::photo
