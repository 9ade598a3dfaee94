// Verified matches of a COLMAP database (ours or COLMAP's) checked against a synthetic truth: a
// `synth face` directory (sparse/ with the true cameras and cam_from_world, mesh.ply the true
// surface). A keypoint of image 1 is cast along its pixel ray (undistorted through the true
// camera) onto the mesh, the first hit is projected into image 2, and the match is true when the
// matched keypoint lies within `tolerance_px` of that projection. Keypoints whose ray misses the
// mesh, or whose hit does not project into image 2, are not counted ("checked" excludes them).
// Images are paired with the truth by file name.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace tk::photo {

struct TruthPairCheck {
  std::string name1, name2;
  int inliers = 0;  // verified matches in two_view_geometries
  int checked = 0;  // of them, with a truth (ray hits the mesh, projects into image 2)
  int within = 0;   // of the checked, within the tolerance
};

struct TruthCheck {
  double tolerance_px = 2.0;
  std::vector<TruthPairCheck> pairs;  // every pair with verified matches
  long inliers = 0, checked = 0, within = 0;
  double Share() const { return checked > 0 ? static_cast<double>(within) / checked : 0.0; }
};

// Throws tk::Error naming the file: unreadable database or truth, an image of the database
// without a truth image of the same file name.
TruthCheck CheckMatchesAgainstTruth(const std::filesystem::path& database,
                                    const std::filesystem::path& truth_dir,
                                    double tolerance_px = 2.0);

// The check as JSON: tolerance, totals, share, and per pair name1, name2, inliers, checked,
// within, share.
std::string TruthCheckJsonText(const TruthCheck& check);

}  // namespace tk::photo
