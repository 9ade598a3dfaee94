#include <cmath>
#include <system_error>

#include "colmap_model_internal.hpp"
#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"

namespace tk::io {

std::size_t ColmapImage::NumPoints3D() const {
  std::size_t n = 0;
  for (const ColmapPoint2D& p : points2D) n += p.HasPoint3D() ? 1 : 0;
  return n;
}

std::size_t ColmapModel::NumObservations() const {
  std::size_t n = 0;
  for (const auto& [id, image] : images) n += image.NumPoints3D();
  return n;
}

double ColmapModel::MeanTrackLength() const {
  return points3D.empty() ? 0.0
                          : static_cast<double>(NumObservations()) /
                                static_cast<double>(points3D.size());
}

double ColmapModel::MeanObservationsPerImage() const {
  return images.empty() ? 0.0
                        : static_cast<double>(NumObservations()) /
                              static_cast<double>(images.size());
}

void ColmapModel::Validate(const std::string& source) const {
  for (const auto& [id, camera] : cameras) {
    camera.Validate(source + ": camera " + std::to_string(id));
  }
  for (const auto& [id, image] : images) {
    const std::string where = source + ": image " + std::to_string(id) + " ('" + image.name + "')";
    if (image.name.empty()) throw Error(where + " has an empty name");
    if (cameras.count(image.camera_id) == 0) {
      throw Error(where + " refers to camera " + std::to_string(image.camera_id) +
                  ", which is not in the model");
    }
    detail::CanonicalQuaternion(image.cam_from_world.rotation, where);
    if (!image.cam_from_world.translation.allFinite()) {
      throw Error(where + " has a NaN or infinite translation");
    }
    for (std::size_t i = 0; i < image.points2D.size(); ++i) {
      const ColmapPoint2D& p = image.points2D[i];
      if (!p.xy.allFinite()) {
        throw Error(where + ": point2D " + std::to_string(i) + " is NaN or infinite");
      }
      if (!p.HasPoint3D()) continue;
      const auto point = points3D.find(p.point3D_id);
      if (point == points3D.end()) {
        throw Error(where + ": point2D " + std::to_string(i) + " refers to point3D " +
                    std::to_string(p.point3D_id) + ", which is not in the model");
      }
      const ColmapTrackElement element{id, static_cast<std::uint32_t>(i)};
      const auto& track = point->second.track;
      if (std::find(track.begin(), track.end(), element) == track.end()) {
        throw Error(where + ": point2D " + std::to_string(i) + " refers to point3D " +
                    std::to_string(p.point3D_id) + ", whose track does not contain it");
      }
    }
  }
  for (const auto& [id, point] : points3D) {
    const std::string where = source + ": point3D " + std::to_string(id);
    if (id == kInvalidPoint3DId) throw Error(where + " uses the reserved invalid id");
    if (!point.xyz.allFinite()) throw Error(where + " has NaN or infinite coordinates");
    if (!std::isfinite(point.error)) throw Error(where + " has a NaN or infinite error");
    for (const ColmapTrackElement& element : point.track) {
      const auto image = images.find(element.image_id);
      if (image == images.end()) {
        throw Error(where + ": track refers to image " + std::to_string(element.image_id) +
                    ", which is not in the model");
      }
      const auto& points2D = image->second.points2D;
      if (element.point2D_idx >= points2D.size()) {
        throw Error(where + ": track refers to point2D " + std::to_string(element.point2D_idx) +
                    " of image " + std::to_string(element.image_id) + ", which has only " +
                    std::to_string(points2D.size()));
      }
      if (points2D[element.point2D_idx].point3D_id != id) {
        throw Error(where + ": track element (image " + std::to_string(element.image_id) +
                    ", point2D " + std::to_string(element.point2D_idx) +
                    ") does not refer back to this point");
      }
    }
  }
}

namespace detail {

Eigen::Quaterniond CanonicalQuaternion(const Eigen::Quaterniond& q, const std::string& where) {
  const double squared_norm = q.squaredNorm();
  if (!std::isfinite(squared_norm) || !q.coeffs().allFinite()) {
    throw Error(where + " has a NaN or infinite quaternion");
  }
  if (!(squared_norm > 0.0)) throw Error(where + " has a zero quaternion");
  constexpr double kUnitTolerance = 1e-12;  // far below any written digit, far above rounding
  if (std::abs(squared_norm - 1.0) <= kUnitTolerance) return q;
  return q.normalized();
}

}  // namespace detail

ColmapFormat DetectColmapFormat(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    throw Error(dir.string() + ": not a folder (a COLMAP model is a folder with cameras, images "
                               "and points3D .bin or .txt)");
  }
  auto has_all = [&](const char* ext) {
    for (const char* name : detail::kColmapFiles) {
      if (!std::filesystem::is_regular_file(dir / (std::string(name) + ext), ec)) return false;
    }
    return true;
  };
  if (has_all(".bin")) return ColmapFormat::kBinary;
  if (has_all(".txt")) return ColmapFormat::kText;
  std::string missing;
  for (const char* name : detail::kColmapFiles) {
    if (!std::filesystem::is_regular_file(dir / (std::string(name) + ".txt"), ec)) {
      missing += std::string(missing.empty() ? "" : ", ") + name + ".txt";
    }
  }
  throw Error(dir.string() + ": not a COLMAP model: need cameras, images and points3D as .bin or "
                             ".txt (missing " + missing + ")");
}

ColmapModel ReadColmapModel(const std::filesystem::path& dir) {
  return ReadColmapModel(dir, DetectColmapFormat(dir));
}

ColmapModel ReadColmapModel(const std::filesystem::path& dir, ColmapFormat format) {
  ColmapModel model =
      format == ColmapFormat::kBinary ? detail::ReadColmapBinary(dir) : detail::ReadColmapText(dir);
  model.Validate(dir.string());
  return model;
}

void WriteColmapModel(const std::filesystem::path& dir, const ColmapModel& model,
                      ColmapFormat format) {
  model.Validate(dir.string());
  core::AtomicDirectory out(dir);
  if (format == ColmapFormat::kBinary) {
    detail::WriteColmapBinary(out.path(), model);
  } else {
    detail::WriteColmapText(out.path(), model);
  }
  out.Commit();
  const char* stale_ext = format == ColmapFormat::kBinary ? ".txt" : ".bin";
  for (const char* name : detail::kColmapFiles) {
    std::error_code ec;
    std::filesystem::remove(dir / (std::string(name) + stale_ext), ec);
  }
}

}  // namespace tk::io
