// How the tools that read photographs (calibrate, match, sfm's point colours, densify, and the
// fusion tools that project into a calibrated photo) decode them, so that they all see the same
// pixel array and a calibration or a database's cameras fit every image:
//
// - stored pixel order: a JPEG's EXIF orientation flag is ignored, as COLMAP does (its cameras'
//   width and height are those of the stored array). OpenCV's imread would rotate the image, and
//   a database written from rotated pixels would not fit COLMAP's own reading of the same files;
// - 8 bits per channel: a 16-bit image is scaled by 255 / 65535 (its full range onto 0..255, not
//   clipped); other depths are converted as OpenCV's imread does;
// - greyscale or 3-channel BGR, whatever the file holds (a grey file read as colour is replicated).
//
// This header carries cv::Mat: include it only from the translation units that already wrap
// OpenCV.
#pragma once

#include <filesystem>
#include <opencv2/core/mat.hpp>

namespace tk::io {

enum class PhotoChannels { kGrey, kBgr };

// CV_8UC1 (kGrey) or CV_8UC3 (kBgr). Throws tk::Error naming the file when it cannot be decoded.
cv::Mat ReadPhoto(const std::filesystem::path& path, PhotoChannels channels);

// The EXIF orientation flag of a JPEG (1..8; 1 = upright, 6 = to be rotated 90 deg clockwise for
// viewing), or 0 when the file is not a JPEG, has no EXIF block or the block has no such tag.
// Reads only the file's header segments; never throws for a malformed block (answers 0).
int JpegExifOrientation(const std::filesystem::path& path);

}  // namespace tk::io
