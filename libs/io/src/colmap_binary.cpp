// COLMAP 3.8 binary models: cameras.bin, images.bin, points3D.bin (little-endian).
#include <cstring>
#include <fstream>
#include <sstream>

#include "byte_order.hpp"
#include "colmap_model_internal.hpp"
#include "tk/core/error.hpp"

namespace tk::io::detail {
namespace {

// Smallest record sizes, to reject counts the file cannot hold before allocating anything.
constexpr std::uint64_t kMinCameraBytes = 4 + 4 + 8 + 8 + 3 * 8;
constexpr std::uint64_t kMinImageBytes = 4 + 7 * 8 + 4 + 1 + 8;
constexpr std::uint64_t kPoint2DBytes = 8 + 8 + 8;
constexpr std::uint64_t kMinPoint3DBytes = 8 + 3 * 8 + 3 + 8 + 8;
constexpr std::uint64_t kTrackElementBytes = 4 + 4;

class BinaryReader {
 public:
  explicit BinaryReader(const std::filesystem::path& path) : name_(path.string()) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(name_ + ": cannot open");
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) throw Error(name_ + ": read error");
    data_ = ss.str();
  }

  template <typename T>
  T Read(const char* what) {
    if (Remaining() < sizeof(T)) {
      Fail(std::string("truncated: ") + what + " needs " + std::to_string(sizeof(T)) +
           " bytes, " + std::to_string(Remaining()) + " left");
    }
    const T value = Load<T>(reinterpret_cast<const unsigned char*>(data_.data()) + pos_);
    pos_ += sizeof(T);
    return value;
  }

  std::string ReadName() {
    const std::size_t end = data_.find('\0', pos_);
    if (end == std::string::npos) Fail("truncated: image name without its terminating NUL");
    std::string name = data_.substr(pos_, end - pos_);
    pos_ = end + 1;
    return name;
  }

  // A count of records of at least `min_bytes` each; larger than the rest of the file can hold
  // is an error (no allocation from a corrupt count).
  std::uint64_t ReadCount(const char* what, std::uint64_t min_bytes) {
    const auto count = Read<std::uint64_t>(what);
    if (count > Remaining() / min_bytes) {
      Fail(std::string(what) + " " + std::to_string(count) + " is more than the " +
           std::to_string(Remaining()) + " remaining bytes can hold");
    }
    return count;
  }

  void ExpectEnd() const {
    if (Remaining() != 0) {
      Fail(std::to_string(Remaining()) + " unexpected trailing bytes after the last record");
    }
  }

  std::uint64_t Remaining() const { return data_.size() - pos_; }

  [[noreturn]] void Fail(const std::string& message) const {
    throw Error(name_ + ": byte " + std::to_string(pos_) + ": " + message);
  }

 private:
  std::string name_;
  std::string data_;
  std::size_t pos_ = 0;
};

class BinaryWriter {
 public:
  template <typename T>
  void Write(T value) {
    unsigned char bytes[sizeof(T)];
    Store<T>(bytes, value);
    data_.append(reinterpret_cast<const char*>(bytes), sizeof(T));
  }
  void WriteName(const std::string& name) {
    data_ += name;
    data_ += '\0';
  }
  void Save(const std::filesystem::path& path) const {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(data_.data(), static_cast<std::streamsize>(data_.size()));
    out.flush();
    if (!out) throw Error(path.string() + ": write failed");
  }

 private:
  std::string data_;
};

void ReadCameras(const std::filesystem::path& path, ColmapModel* model) {
  BinaryReader in(path);
  const std::uint64_t count = in.ReadCount("camera count", kMinCameraBytes);
  for (std::uint64_t i = 0; i < count; ++i) {
    const auto id = in.Read<std::uint32_t>("camera id");
    const auto model_id = in.Read<std::int32_t>("camera model id");
    geometry::Camera camera;
    try {
      camera.model = geometry::CameraModelFromId(model_id);
    } catch (const Error& e) {
      in.Fail(std::string("camera ") + std::to_string(id) + ": " + e.what());
    }
    const auto width = in.Read<std::uint64_t>("camera width");
    const auto height = in.Read<std::uint64_t>("camera height");
    constexpr std::uint64_t kMaxSide = 2147483647;
    if (width == 0 || height == 0 || width > kMaxSide || height > kMaxSide) {
      in.Fail("camera " + std::to_string(id) + ": size " + std::to_string(width) + "x" +
              std::to_string(height) + " out of range");
    }
    camera.width = static_cast<int>(width);
    camera.height = static_cast<int>(height);
    camera.params.resize(geometry::NumParams(camera.model));
    for (double& param : camera.params) param = in.Read<double>("camera parameter");
    if (!model->cameras.emplace(id, std::move(camera)).second) {
      in.Fail("duplicate camera id " + std::to_string(id));
    }
    model->camera_order.push_back(id);
  }
  in.ExpectEnd();
}

void ReadImages(const std::filesystem::path& path, ColmapModel* model) {
  BinaryReader in(path);
  const std::uint64_t count = in.ReadCount("image count", kMinImageBytes);
  for (std::uint64_t i = 0; i < count; ++i) {
    const auto id = in.Read<std::uint32_t>("image id");
    ColmapImage image;
    double q[4];
    for (double& v : q) v = in.Read<double>("image quaternion");
    try {
      image.cam_from_world.rotation = CanonicalQuaternion(Eigen::Quaterniond(q[0], q[1], q[2], q[3]),
                                                          "image " + std::to_string(id));
    } catch (const Error& e) {
      in.Fail(e.what());
    }
    for (int k = 0; k < 3; ++k) image.cam_from_world.translation(k) = in.Read<double>("image tvec");
    image.camera_id = in.Read<std::uint32_t>("image camera id");
    image.name = in.ReadName();
    const std::uint64_t num_points = in.ReadCount("image points2D count", kPoint2DBytes);
    image.points2D.resize(num_points);
    for (ColmapPoint2D& point : image.points2D) {
      point.xy.x() = in.Read<double>("point2D x");
      point.xy.y() = in.Read<double>("point2D y");
      point.point3D_id = in.Read<std::uint64_t>("point2D point3D id");
    }
    if (!model->images.emplace(id, std::move(image)).second) {
      in.Fail("duplicate image id " + std::to_string(id));
    }
    model->image_order.push_back(id);
  }
  in.ExpectEnd();
}

void ReadPoints3D(const std::filesystem::path& path, ColmapModel* model) {
  BinaryReader in(path);
  const std::uint64_t count = in.ReadCount("point3D count", kMinPoint3DBytes);
  for (std::uint64_t i = 0; i < count; ++i) {
    const auto id = in.Read<std::uint64_t>("point3D id");
    ColmapPoint3D point;
    for (int k = 0; k < 3; ++k) point.xyz(k) = in.Read<double>("point3D xyz");
    for (std::uint8_t& c : point.rgb) c = in.Read<std::uint8_t>("point3D color");
    point.error = in.Read<double>("point3D error");
    const std::uint64_t length = in.ReadCount("track length", kTrackElementBytes);
    point.track.resize(length);
    for (ColmapTrackElement& element : point.track) {
      element.image_id = in.Read<std::uint32_t>("track image id");
      element.point2D_idx = in.Read<std::uint32_t>("track point2D index");
    }
    if (!model->points3D.emplace(id, std::move(point)).second) {
      in.Fail("duplicate point3D id " + std::to_string(id));
    }
    model->point3D_order.push_back(id);
  }
  in.ExpectEnd();
}

}  // namespace

ColmapModel ReadColmapBinary(const std::filesystem::path& dir) {
  ColmapModel model;
  ReadCameras(dir / "cameras.bin", &model);
  ReadImages(dir / "images.bin", &model);
  ReadPoints3D(dir / "points3D.bin", &model);
  return model;
}

void WriteColmapBinary(const std::filesystem::path& dir, const ColmapModel& model) {
  BinaryWriter cameras;
  cameras.Write<std::uint64_t>(model.cameras.size());
  for (const std::uint32_t id : WriteOrder(model.cameras, model.camera_order)) {
    const geometry::Camera& camera = model.cameras.at(id);
    cameras.Write<std::uint32_t>(id);
    cameras.Write<std::int32_t>(geometry::CameraModelId(camera.model));
    cameras.Write<std::uint64_t>(static_cast<std::uint64_t>(camera.width));
    cameras.Write<std::uint64_t>(static_cast<std::uint64_t>(camera.height));
    for (const double param : camera.params) cameras.Write<double>(param);
  }
  cameras.Save(dir / "cameras.bin");

  BinaryWriter images;
  images.Write<std::uint64_t>(model.images.size());
  for (const std::uint32_t id : WriteOrder(model.images, model.image_order)) {
    const ColmapImage& image = model.images.at(id);
    if (image.name.find('\0') != std::string::npos) {
      throw Error((dir / "images.bin").string() + ": image " + std::to_string(id) +
                  " name holds a NUL character");
    }
    const Eigen::Quaterniond q =
        CanonicalQuaternion(image.cam_from_world.rotation, "image " + std::to_string(id));
    images.Write<std::uint32_t>(id);
    for (const double v : {q.w(), q.x(), q.y(), q.z()}) images.Write<double>(v);
    for (int k = 0; k < 3; ++k) images.Write<double>(image.cam_from_world.translation(k));
    images.Write<std::uint32_t>(image.camera_id);
    images.WriteName(image.name);
    images.Write<std::uint64_t>(image.points2D.size());
    for (const ColmapPoint2D& point : image.points2D) {
      images.Write<double>(point.xy.x());
      images.Write<double>(point.xy.y());
      images.Write<std::uint64_t>(point.point3D_id);
    }
  }
  images.Save(dir / "images.bin");

  BinaryWriter points;
  points.Write<std::uint64_t>(model.points3D.size());
  for (const std::uint64_t id : WriteOrder(model.points3D, model.point3D_order)) {
    const ColmapPoint3D& point = model.points3D.at(id);
    points.Write<std::uint64_t>(id);
    for (int k = 0; k < 3; ++k) points.Write<double>(point.xyz(k));
    for (const std::uint8_t c : point.rgb) points.Write<std::uint8_t>(c);
    points.Write<double>(point.error);
    points.Write<std::uint64_t>(point.track.size());
    for (const ColmapTrackElement& element : point.track) {
      points.Write<std::uint32_t>(element.image_id);
      points.Write<std::uint32_t>(element.point2D_idx);
    }
  }
  points.Save(dir / "points3D.bin");
}

}  // namespace tk::io::detail
