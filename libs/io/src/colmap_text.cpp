// COLMAP 3.8 text models: cameras.txt, images.txt, points3D.txt.
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string_view>

#include "colmap_model_internal.hpp"
#include "tk/core/error.hpp"

namespace tk::io::detail {
namespace {

// printf("%.17g"): what COLMAP's streams write with precision(17).
void AppendDouble(std::string* out, double value) {
  char buffer[64];
  const auto result =
      std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, 17);
  out->append(buffer, result.ptr);
}

template <typename Int>
void AppendInt(std::string* out, Int value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  out->append(buffer, result.ptr);
}

std::string ReadWholeFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error(path.string() + ": read error");
  return ss.str();
}

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view Trim(std::string_view s) {
  while (!s.empty() && IsSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsSpace(s.back())) s.remove_suffix(1);
  return s;
}

// Lines of a text file with their numbers, for error messages.
class LineReader {
 public:
  explicit LineReader(const std::filesystem::path& path)
      : name_(path.string()), text_(ReadWholeFile(path)) {}

  // Next raw line (without "\n"); false at the end.
  bool Next(std::string_view* line) {
    if (pos_ >= text_.size()) return false;
    const std::size_t end = text_.find('\n', pos_);
    const std::size_t stop = end == std::string::npos ? text_.size() : end;
    *line = std::string_view(text_).substr(pos_, stop - pos_);
    pos_ = end == std::string::npos ? text_.size() : end + 1;
    ++line_number_;
    return true;
  }
  // Next line that is neither empty nor a comment, trimmed.
  bool NextData(std::string_view* line) {
    while (Next(line)) {
      *line = Trim(*line);
      if (!line->empty() && line->front() != '#') return true;
    }
    return false;
  }

  [[noreturn]] void Fail(const std::string& message) const {
    throw Error(name_ + ":" + std::to_string(line_number_) + ": " + message);
  }

 private:
  std::string name_;
  std::string text_;
  std::size_t pos_ = 0;
  int line_number_ = 0;
};

class Tokens {
 public:
  Tokens(std::string_view line, const LineReader& reader) : line_(line), reader_(reader) {
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && IsSpace(line[i])) ++i;
      if (i >= line.size()) break;
      std::size_t j = i;
      while (j < line.size() && !IsSpace(line[j])) ++j;
      starts_.push_back(i);
      tokens_.push_back(line.substr(i, j - i));
      i = j;
    }
  }
  std::size_t size() const { return tokens_.size(); }
  std::string_view operator[](std::size_t i) const { return tokens_[i]; }
  // The rest of the line from token i on (image names may hold spaces).
  std::string_view RestFrom(std::size_t i) const { return Trim(line_.substr(starts_[i])); }

  double Double(std::size_t i, const char* what) const {
    std::string_view t = tokens_.at(i);
    if (!t.empty() && t.front() == '+') t.remove_prefix(1);
    double value = 0;
    const auto result = std::from_chars(t.data(), t.data() + t.size(), value);
    if (result.ec != std::errc() || result.ptr != t.data() + t.size()) {
      reader_.Fail(std::string("expected a number for ") + what + ", got '" +
                   std::string(tokens_[i]) + "'");
    }
    if (!std::isfinite(value)) reader_.Fail(std::string(what) + " is NaN or infinite");
    return value;
  }
  template <typename Int>
  Int Integer(std::size_t i, const char* what) const {
    const std::string_view t = tokens_.at(i);
    Int value = 0;
    const auto result = std::from_chars(t.data(), t.data() + t.size(), value);
    if (result.ec != std::errc() || result.ptr != t.data() + t.size()) {
      reader_.Fail(std::string("expected an integer in range for ") + what + ", got '" +
                   std::string(t) + "'");
    }
    return value;
  }

 private:
  std::string_view line_;
  const LineReader& reader_;
  std::vector<std::size_t> starts_;
  std::vector<std::string_view> tokens_;
};

void ReadCameras(const std::filesystem::path& path, ColmapModel* model) {
  LineReader reader(path);
  std::string_view line;
  while (reader.NextData(&line)) {
    const Tokens t(line, reader);
    if (t.size() < 5) reader.Fail("expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]");
    const auto id = t.Integer<std::uint32_t>(0, "CAMERA_ID");
    geometry::Camera camera;
    try {
      camera.model = geometry::CameraModelFromName(std::string(t[1]));
    } catch (const Error& e) {
      reader.Fail(e.what());
    }
    camera.width = t.Integer<int>(2, "WIDTH");
    camera.height = t.Integer<int>(3, "HEIGHT");
    const std::size_t expected = geometry::NumParams(camera.model);
    if (t.size() - 4 != expected) {
      reader.Fail(std::string("camera model ") + geometry::CameraModelName(camera.model) +
                  " takes " + std::to_string(expected) + " parameters, got " +
                  std::to_string(t.size() - 4));
    }
    for (std::size_t i = 4; i < t.size(); ++i) camera.params.push_back(t.Double(i, "PARAMS"));
    if (!model->cameras.emplace(id, std::move(camera)).second) {
      reader.Fail("duplicate camera id " + std::to_string(id));
    }
    model->camera_order.push_back(id);
  }
}

void ReadImages(const std::filesystem::path& path, ColmapModel* model) {
  LineReader reader(path);
  std::string_view line;
  while (reader.NextData(&line)) {
    const Tokens t(line, reader);
    if (t.size() < 10) {
      reader.Fail("expected IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME");
    }
    const auto id = t.Integer<std::uint32_t>(0, "IMAGE_ID");
    ColmapImage image;
    const Eigen::Quaterniond q(t.Double(1, "QW"), t.Double(2, "QX"), t.Double(3, "QY"),
                               t.Double(4, "QZ"));
    try {
      image.cam_from_world.rotation = CanonicalQuaternion(q, "image " + std::to_string(id));
    } catch (const Error& e) {
      reader.Fail(e.what());
    }
    image.cam_from_world.translation =
        Eigen::Vector3d(t.Double(5, "TX"), t.Double(6, "TY"), t.Double(7, "TZ"));
    image.camera_id = t.Integer<std::uint32_t>(8, "CAMERA_ID");
    image.name = std::string(t.RestFrom(9));

    // The POINTS2D line follows directly, and may be empty.
    std::string_view points_line;
    if (!reader.Next(&points_line)) {
      reader.Fail("image " + std::to_string(id) + " has no POINTS2D line");
    }
    const Tokens p(points_line, reader);
    if (p.size() % 3 != 0) reader.Fail("POINTS2D must be triples (X, Y, POINT3D_ID)");
    image.points2D.resize(p.size() / 3);
    for (std::size_t i = 0; i < image.points2D.size(); ++i) {
      ColmapPoint2D& point = image.points2D[i];
      point.xy = Eigen::Vector2d(p.Double(3 * i, "X"), p.Double(3 * i + 1, "Y"));
      if (p[3 * i + 2] == "-1") {
        point.point3D_id = kInvalidPoint3DId;
      } else {
        point.point3D_id = p.Integer<std::uint64_t>(3 * i + 2, "POINT3D_ID");
      }
    }
    if (!model->images.emplace(id, std::move(image)).second) {
      reader.Fail("duplicate image id " + std::to_string(id));
    }
    model->image_order.push_back(id);
  }
}

void ReadPoints3D(const std::filesystem::path& path, ColmapModel* model) {
  LineReader reader(path);
  std::string_view line;
  while (reader.NextData(&line)) {
    const Tokens t(line, reader);
    if (t.size() < 8) reader.Fail("expected POINT3D_ID X Y Z R G B ERROR TRACK[]");
    if ((t.size() - 8) % 2 != 0) reader.Fail("TRACK must be pairs (IMAGE_ID, POINT2D_IDX)");
    const auto id = t.Integer<std::uint64_t>(0, "POINT3D_ID");
    ColmapPoint3D point;
    point.xyz = Eigen::Vector3d(t.Double(1, "X"), t.Double(2, "Y"), t.Double(3, "Z"));
    point.rgb = {t.Integer<std::uint8_t>(4, "R"), t.Integer<std::uint8_t>(5, "G"),
                 t.Integer<std::uint8_t>(6, "B")};
    point.error = t.Double(7, "ERROR");
    point.track.resize((t.size() - 8) / 2);
    for (std::size_t i = 0; i < point.track.size(); ++i) {
      point.track[i].image_id = t.Integer<std::uint32_t>(8 + 2 * i, "IMAGE_ID");
      point.track[i].point2D_idx = t.Integer<std::uint32_t>(9 + 2 * i, "POINT2D_IDX");
    }
    if (!model->points3D.emplace(id, std::move(point)).second) {
      reader.Fail("duplicate point3D id " + std::to_string(id));
    }
    model->point3D_order.push_back(id);
  }
}

void WriteText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.flush();
  if (!out) throw Error(path.string() + ": write failed");
}

}  // namespace

ColmapModel ReadColmapText(const std::filesystem::path& dir) {
  ColmapModel model;
  ReadCameras(dir / "cameras.txt", &model);
  ReadImages(dir / "images.txt", &model);
  ReadPoints3D(dir / "points3D.txt", &model);
  return model;
}

void WriteColmapText(const std::filesystem::path& dir, const ColmapModel& model) {
  std::string text;
  text += "# Camera list with one line of data per camera:\n";
  text += "#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  text += "# Number of cameras: ";
  AppendInt(&text, model.cameras.size());
  text += "\n";
  for (const std::uint32_t id : WriteOrder(model.cameras, model.camera_order)) {
    const geometry::Camera& camera = model.cameras.at(id);
    AppendInt(&text, id);
    text += ' ';
    text += geometry::CameraModelName(camera.model);
    text += ' ';
    AppendInt(&text, camera.width);
    text += ' ';
    AppendInt(&text, camera.height);
    for (const double param : camera.params) {
      text += ' ';
      AppendDouble(&text, param);
    }
    text += '\n';
  }
  WriteText(dir / "cameras.txt", text);

  text.clear();
  text += "# Image list with two lines of data per image:\n";
  text += "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n";
  text += "#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  text += "# Number of images: ";
  AppendInt(&text, model.images.size());
  text += ", mean observations per image: ";
  AppendDouble(&text, model.MeanObservationsPerImage());
  text += "\n";
  for (const std::uint32_t id : WriteOrder(model.images, model.image_order)) {
    const ColmapImage& image = model.images.at(id);
    for (const char c : image.name) {
      if (IsSpace(c) || c == '\n') {
        throw Error((dir / "images.txt").string() + ": image " + std::to_string(id) + " name '" +
                    image.name +
                    "' holds whitespace, which COLMAP's text format cannot store (use binary)");
      }
    }
    const Eigen::Quaterniond q =
        CanonicalQuaternion(image.cam_from_world.rotation, "image " + std::to_string(id));
    AppendInt(&text, id);
    for (const double v : {q.w(), q.x(), q.y(), q.z(), image.cam_from_world.translation.x(),
                           image.cam_from_world.translation.y(),
                           image.cam_from_world.translation.z()}) {
      text += ' ';
      AppendDouble(&text, v);
    }
    text += ' ';
    AppendInt(&text, image.camera_id);
    text += ' ';
    text += image.name;
    text += '\n';
    bool first = true;
    for (const ColmapPoint2D& point : image.points2D) {
      if (!first) text += ' ';
      first = false;
      AppendDouble(&text, point.xy.x());
      text += ' ';
      AppendDouble(&text, point.xy.y());
      text += ' ';
      if (point.HasPoint3D()) {
        AppendInt(&text, point.point3D_id);
      } else {
        text += "-1";
      }
    }
    text += '\n';
  }
  WriteText(dir / "images.txt", text);

  text.clear();
  text += "# 3D point list with one line of data per point:\n";
  text += "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
  text += "# Number of points: ";
  AppendInt(&text, model.points3D.size());
  text += ", mean track length: ";
  AppendDouble(&text, model.MeanTrackLength());
  text += "\n";
  for (const std::uint64_t id : WriteOrder(model.points3D, model.point3D_order)) {
    const ColmapPoint3D& point = model.points3D.at(id);
    AppendInt(&text, id);
    for (const double v : {point.xyz.x(), point.xyz.y(), point.xyz.z()}) {
      text += ' ';
      AppendDouble(&text, v);
    }
    for (const std::uint8_t c : point.rgb) {
      text += ' ';
      AppendInt(&text, static_cast<int>(c));
    }
    text += ' ';
    AppendDouble(&text, point.error);
    // COLMAP writes "ERROR " and then the track without its trailing space: a point without a
    // track keeps the space.
    text += ' ';
    bool first = true;
    for (const ColmapTrackElement& element : point.track) {
      if (!first) text += ' ';
      first = false;
      AppendInt(&text, element.image_id);
      text += ' ';
      AppendInt(&text, element.point2D_idx);
    }
    text += '\n';
  }
  WriteText(dir / "points3D.txt", text);
}

}  // namespace tk::io::detail
