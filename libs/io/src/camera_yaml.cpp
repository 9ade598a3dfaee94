// The one translation unit that includes OpenCV's FileStorage for camera intrinsics.
#include "tk/io/camera_yaml.hpp"

#include <cmath>
#include <opencv2/core.hpp>
#include <system_error>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"

namespace tk::io {
namespace {

[[noreturn]] void Fail(const std::string& source, const std::string& key, const std::string& what) {
  throw Error(source + ": key '" + key + "' " + what);
}

bool IsFinite(const Eigen::MatrixXd& m) { return m.allFinite(); }

// cv::Exception::what() spans lines and names OpenCV's sources; keep the description and where.
std::string Describe(const cv::Exception& e) {
  return e.func.empty() ? e.err : e.err + " (" + e.func + ")";
}

cv::FileNode Required(const cv::FileStorage& fs, const std::string& source,
                      const std::string& key) {
  cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) Fail(source, key, "is missing");
  return node;
}

int ReadInt(const cv::FileNode& node, const std::string& source, const std::string& key) {
  if (node.isInt()) return static_cast<int>(node);
  if (node.isReal()) {
    const double value = static_cast<double>(node);
    if (std::isfinite(value) && value == std::floor(value) && std::abs(value) < 2147483647.0) {
      return static_cast<int>(value);
    }
  }
  Fail(source, key, "is not an integer");
}

double ReadReal(const cv::FileNode& node, const std::string& source, const std::string& key) {
  if (!node.isInt() && !node.isReal()) Fail(source, key, "is not a number");
  const double value = static_cast<double>(node);
  if (!std::isfinite(value)) Fail(source, key, "is NaN or infinite");
  return value;
}

std::optional<int> OptionalInt(const cv::FileStorage& fs, const std::string& source,
                               const std::string& key) {
  const cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) return std::nullopt;
  return ReadInt(node, source, key);
}

std::optional<double> OptionalReal(const cv::FileStorage& fs, const std::string& source,
                                   const std::string& key) {
  const cv::FileNode node = fs[key];
  if (node.empty() || node.isNone()) return std::nullopt;
  return ReadReal(node, source, key);
}

// A matrix node (opencv-matrix) as doubles.
Eigen::MatrixXd ReadMatrix(const cv::FileNode& node, const std::string& source,
                           const std::string& key) {
  if (!node.isMap()) Fail(source, key, "is not an OpenCV matrix (rows, cols, dt, data)");
  // OpenCV allocates rows x cols before it counts the data: check the shape against the data
  // first, so a corrupt `rows` is an error and not an allocation of gigabytes.
  const cv::FileNode rows_node = node["rows"], cols_node = node["cols"], data = node["data"];
  if (!rows_node.isInt() || !cols_node.isInt() || !data.isSeq()) {
    Fail(source, key, "is not an OpenCV matrix (integer rows and cols, a data list)");
  }
  const int rows = static_cast<int>(rows_node), cols = static_cast<int>(cols_node);
  if (rows < 0 || cols < 0 || static_cast<long long>(rows) * cols != static_cast<long long>(data.size())) {
    Fail(source, key, "has rows x cols = " + std::to_string(rows) + " x " + std::to_string(cols) + " but " +
                          std::to_string(data.size()) + " values");
  }
  cv::Mat mat;
  try {
    node >> mat;
  } catch (const cv::Exception& e) {
    Fail(source, key, "is not a valid OpenCV matrix: " + Describe(e));
  }
  if (mat.empty()) Fail(source, key, "is an empty or malformed matrix");
  if (mat.channels() != 1) Fail(source, key, "has " + std::to_string(mat.channels()) + " channels");
  cv::Mat as_double;
  mat.convertTo(as_double, CV_64F);
  Eigen::MatrixXd out(as_double.rows, as_double.cols);
  for (int r = 0; r < as_double.rows; ++r) {
    for (int c = 0; c < as_double.cols; ++c) out(r, c) = as_double.at<double>(r, c);
  }
  if (!IsFinite(out)) Fail(source, key, "has NaN or infinite values");
  return out;
}

Eigen::VectorXd ReadVector(const cv::FileNode& node, const std::string& source,
                           const std::string& key) {
  if (node.isSeq()) {  // a plain list, as FileStorage writes a std::vector
    Eigen::VectorXd out(static_cast<Eigen::Index>(node.size()));
    Eigen::Index i = 0;
    for (const cv::FileNode& item : node) out(i++) = ReadReal(item, source, key);
    return out;
  }
  const Eigen::MatrixXd m = ReadMatrix(node, source, key);
  if (m.rows() != 1 && m.cols() != 1) {
    Fail(source, key, "must be a 1xN or Nx1 matrix, got " + std::to_string(m.rows()) + "x" +
                          std::to_string(m.cols()));
  }
  return Eigen::Map<const Eigen::VectorXd>(m.data(), m.size());
}

cv::Mat ToCv(const Eigen::MatrixXd& m) {
  cv::Mat mat(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < mat.rows; ++r) {
    for (int c = 0; c < mat.cols; ++c) mat.at<double>(r, c) = m(r, c);
  }
  return mat;
}

}  // namespace

void CameraIntrinsicsFile::Validate(const std::string& source) const {
  if (image_width <= 0) Fail(source, "image_width", "is not positive");
  if (image_height <= 0) Fail(source, "image_height", "is not positive");
  if (nr_of_frames && *nr_of_frames < 0) Fail(source, "nr_of_frames", "is negative");
  if (board_width && *board_width <= 0) Fail(source, "board_width", "is not positive");
  if (board_height && *board_height <= 0) Fail(source, "board_height", "is not positive");
  if (square_size && !(std::isfinite(*square_size) && *square_size > 0)) {
    Fail(source, "square_size", "is not a positive number");
  }
  const Eigen::Matrix3d& k = camera_matrix;
  if (!k.allFinite()) Fail(source, "camera_matrix", "has NaN or infinite values");
  if (!(k(0, 0) > 0) || !(k(1, 1) > 0)) Fail(source, "camera_matrix", "has a focal length <= 0");
  if (k(0, 1) != 0 || k(1, 0) != 0 || k(2, 0) != 0 || k(2, 1) != 0 || k(2, 2) != 1) {
    Fail(source, "camera_matrix", "is not of the form [fx 0 cx; 0 fy cy; 0 0 1]");
  }
  const Eigen::Index n = distortion_coefficients.size();
  if (n != 4 && n != 5 && n != 8 && n != 12 && n != 14) {
    Fail(source, "distortion_coefficients",
         "has " + std::to_string(n) + " values (OpenCV uses 4, 5, 8, 12 or 14)");
  }
  if (!distortion_coefficients.allFinite()) {
    Fail(source, "distortion_coefficients", "has NaN or infinite values");
  }
  if (avg_reprojection_error &&
      !(std::isfinite(*avg_reprojection_error) && *avg_reprojection_error >= 0)) {
    Fail(source, "avg_reprojection_error", "is not a non-negative number");
  }
  for (const double e : per_view_reprojection_errors) {
    if (!(std::isfinite(e) && e >= 0)) {
      Fail(source, "per_view_reprojection_errors", "has a negative, NaN or infinite value");
    }
  }
  if (!extrinsic_parameters.allFinite()) {
    Fail(source, "extrinsic_parameters", "has NaN or infinite values");
  }
}

CameraIntrinsicsFile ReadCameraYaml(const std::filesystem::path& path) {
  const std::string source = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(source + ": no such file");
  if (std::filesystem::is_directory(path, ec)) throw Error(source + ": is a directory");
  if (std::filesystem::file_size(path, ec) == 0) throw Error(source + ": file is empty");

  cv::FileStorage fs;
  try {
    if (!fs.open(source, cv::FileStorage::READ)) {
      throw Error(source + ": cannot open as an OpenCV FileStorage file (YAML, JSON or XML)");
    }
  } catch (const cv::Exception& e) {
    throw Error(source + ": not a valid OpenCV YAML/JSON/XML file: " + Describe(e));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    // OpenCV's parsers let some standard exceptions through on malformed input (found by fuzzing).
    throw Error(source + ": not a valid OpenCV YAML/JSON/XML file (" + e.what() + ")");
  }
  if (!fs.root().isMap()) throw Error(source + ": the top level is not a map of keys");

  CameraIntrinsicsFile out;
  try {
    const cv::FileNode time_node = fs["calibration_time"];
    if (!time_node.empty() && !time_node.isNone()) {
      if (!time_node.isString()) Fail(source, "calibration_time", "is not a string");
      out.calibration_time = static_cast<std::string>(time_node);
    }
    out.nr_of_frames = OptionalInt(fs, source, "nr_of_frames");
    out.image_width = ReadInt(Required(fs, source, "image_width"), source, "image_width");
    out.image_height = ReadInt(Required(fs, source, "image_height"), source, "image_height");
    out.board_width = OptionalInt(fs, source, "board_width");
    out.board_height = OptionalInt(fs, source, "board_height");
    out.square_size = OptionalReal(fs, source, "square_size");
    out.flags = OptionalInt(fs, source, "flags");

    const Eigen::MatrixXd k =
        ReadMatrix(Required(fs, source, "camera_matrix"), source, "camera_matrix");
    if (k.rows() != 3 || k.cols() != 3) {
      Fail(source, "camera_matrix",
           "must be 3x3, got " + std::to_string(k.rows()) + "x" + std::to_string(k.cols()));
    }
    out.camera_matrix = k;
    out.distortion_coefficients =
        ReadVector(Required(fs, source, "distortion_coefficients"), source,
                   "distortion_coefficients");
    out.avg_reprojection_error = OptionalReal(fs, source, "avg_reprojection_error");

    const cv::FileNode per_view = fs["per_view_reprojection_errors"];
    if (!per_view.empty() && !per_view.isNone()) {
      const Eigen::VectorXd errors = ReadVector(per_view, source, "per_view_reprojection_errors");
      out.per_view_reprojection_errors.assign(errors.data(), errors.data() + errors.size());
    }
    const cv::FileNode extrinsics = fs["extrinsic_parameters"];
    if (!extrinsics.empty() && !extrinsics.isNone()) {
      const Eigen::MatrixXd m = ReadMatrix(extrinsics, source, "extrinsic_parameters");
      if (m.cols() != 6) {
        Fail(source, "extrinsic_parameters",
             "must be Nx6 (rvec, tvec per view), got " + std::to_string(m.rows()) + "x" +
                 std::to_string(m.cols()));
      }
      out.extrinsic_parameters = m;
    }
  } catch (const cv::Exception& e) {
    throw Error(source + ": cannot read: " + Describe(e));
  }
  out.Validate(source);
  return out;
}

void WriteCameraYaml(const std::filesystem::path& path, const CameraIntrinsicsFile& intrinsics) {
  const std::string source = path.string();
  const std::string ext = path.extension().string();
  int format = 0;
  if (ext == ".yaml" || ext == ".yml") {
    format = cv::FileStorage::FORMAT_YAML;
  } else if (ext == ".json") {
    format = cv::FileStorage::FORMAT_JSON;
  } else if (ext == ".xml") {
    format = cv::FileStorage::FORMAT_XML;
  } else {
    throw Error(source + ": unknown camera file extension '" + ext +
                "' (use .yaml, .yml, .json or .xml)");
  }
  intrinsics.Validate(source);

  std::string text;
  try {
    cv::FileStorage fs(std::string(), cv::FileStorage::WRITE | cv::FileStorage::MEMORY | format);
    if (!intrinsics.calibration_time.empty()) {
      fs << "calibration_time" << intrinsics.calibration_time;
    }
    if (intrinsics.nr_of_frames) fs << "nr_of_frames" << *intrinsics.nr_of_frames;
    fs << "image_width" << intrinsics.image_width;
    fs << "image_height" << intrinsics.image_height;
    if (intrinsics.board_width) fs << "board_width" << *intrinsics.board_width;
    if (intrinsics.board_height) fs << "board_height" << *intrinsics.board_height;
    if (intrinsics.square_size) fs << "square_size" << *intrinsics.square_size;
    if (intrinsics.flags) fs << "flags" << *intrinsics.flags;
    fs << "camera_matrix" << ToCv(intrinsics.camera_matrix);
    fs << "distortion_coefficients" << ToCv(intrinsics.distortion_coefficients);
    if (intrinsics.avg_reprojection_error) {
      fs << "avg_reprojection_error" << *intrinsics.avg_reprojection_error;
    }
    if (!intrinsics.per_view_reprojection_errors.empty()) {
      const std::vector<double>& e = intrinsics.per_view_reprojection_errors;
      fs << "per_view_reprojection_errors"
         << ToCv(Eigen::Map<const Eigen::VectorXd>(e.data(), static_cast<Eigen::Index>(e.size())));
    }
    if (intrinsics.extrinsic_parameters.rows() > 0) {
      fs << "extrinsic_parameters" << ToCv(intrinsics.extrinsic_parameters);
    }
    text = fs.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw Error(source + ": cannot format camera file: " + Describe(e));
  }
  core::WriteFileAtomically(path, [&](std::ostream& out) { out << text; });
}

geometry::Camera CameraFromIntrinsics(const CameraIntrinsicsFile& intrinsics) {
  return geometry::CameraFromOpenCV(intrinsics.camera_matrix, intrinsics.distortion_coefficients,
                                    intrinsics.image_width, intrinsics.image_height);
}

CameraIntrinsicsFile IntrinsicsFromCamera(const geometry::Camera& camera) {
  camera.Validate("camera");
  const geometry::OpenCVCalibration calibration = camera.ToOpenCV();
  CameraIntrinsicsFile out;
  out.image_width = camera.width;
  out.image_height = camera.height;
  out.camera_matrix = calibration.camera_matrix;
  out.distortion_coefficients = calibration.distortion;
  return out;
}

}  // namespace tk::io
