// XYZ / CSV text clouds (xyz.hpp).
#include "tk/io/xyz.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <limits>
#include <string_view>

#include "cloud_decode.hpp"
#include "cloud_memory.hpp"
#include "input_file.hpp"
#include "text_number.hpp"
#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"

namespace tk::io {
namespace {

using detail::Binding;
using detail::Target;

bool ValidDelimiter(char d) { return d == 0 || d == ',' || d == ';' || d == '\t' || d == ' '; }

std::string Lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Splits `line` at `delim` (' ': runs of spaces and tabs).
void Split(std::string_view line, char delim, std::vector<std::string_view>* out) {
  out->clear();
  if (delim == ' ') {
    std::string_view token;
    while (detail::NextToken(&line, &token)) out->push_back(token);
    return;
  }
  for (;;) {
    const auto at = line.find(delim);
    out->push_back(Trim(line.substr(0, at)));
    if (at == std::string_view::npos) break;
    line.remove_prefix(at + 1);
  }
}

char DetectDelimiter(std::string_view line) {
  for (char d : {',', ';', '\t'}) {
    if (line.find(d) != std::string_view::npos) return d;
  }
  return ' ';
}

bool IsComment(std::string_view line) {
  return line.substr(0, 1) == "#" || line.substr(0, 2) == "//";
}

std::string_view StripComment(std::string_view line) {
  if (line.substr(0, 2) == "//") return Trim(line.substr(2));
  if (line.substr(0, 1) == "#") return Trim(line.substr(1));
  return line;
}

bool AllNumbers(const std::vector<std::string_view>& tokens) {
  double v;
  return std::all_of(tokens.begin(), tokens.end(),
                     [&](std::string_view t) { return detail::ParseDouble(t, &v); });
}

std::vector<Binding> BindColumns(const std::vector<std::string>& names, PointCloud* cloud,
                                 const detail::InputFile& file, bool* normals, bool* colors) {
  std::vector<Binding> b(names.size());
  int xyz = 0, nrm = 0, rgb = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string n = Lower(names[i]);
    const char* axes[3][3] = {
        {"x", "nx", "normal_x"}, {"y", "ny", "normal_y"}, {"z", "nz", "normal_z"}};
    const char* channels[3][2] = {{"red", "r"}, {"green", "g"}, {"blue", "b"}};
    for (int k = 0; k < 3; ++k) {
      if (n == axes[k][0]) b[i] = Binding{Target::kPosition, k}, xyz |= 1 << k;
      if (n == axes[k][1] || n == axes[k][2]) b[i] = Binding{Target::kNormal, k}, nrm |= 1 << k;
      if (n == channels[k][0] || n == channels[k][1])
        b[i] = Binding{Target::kColor, k}, rgb |= 1 << k;
    }
  }
  if (xyz != 7) file.Fail("the columns (" + std::to_string(names.size()) + ") have no x, y and z");
  *normals = nrm == 7;
  *colors = rgb == 7;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if ((b[i].target == Target::kNormal && !*normals) ||
        (b[i].target == Target::kColor && !*colors)) {
      b[i] = Binding{};  // an incomplete triple is an ordinary field
    }
    const std::string n = Lower(names[i]);
    if (b[i].target != Target::kSkip || n == "_" || n == "skip" || names[i].empty()) continue;
    if (cloud->FindField(names[i]) != nullptr) {
      file.Fail("column '" + names[i] + "' is named twice");
    }
    cloud->fields.push_back(ScalarField{names[i], ScalarType::kFloat64, {}});
    b[i] = Binding{Target::kField, static_cast<int>(cloud->fields.size() - 1)};
  }
  return b;
}

// The narrowest type that holds every value exactly.
ScalarType NarrowestType(const std::vector<double>& values) {
  double lo = 0, hi = 0;
  for (double v : values) {
    if (v != std::floor(v) || !std::isfinite(v)) return ScalarType::kFloat64;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (lo >= 0 && hi <= 255) return ScalarType::kUInt8;
  if (lo >= 0 && hi <= 65535) return ScalarType::kUInt16;
  if (lo >= std::numeric_limits<std::int32_t>::min() &&
      hi <= std::numeric_limits<std::int32_t>::max()) {
    return ScalarType::kInt32;
  }
  return ScalarType::kFloat64;
}

}  // namespace

bool XyzReadOptions::Check(std::string* why) const {
  if (!ValidDelimiter(delimiter)) {
    if (why) *why = "the delimiter must be one of , ; tab or space";
    return false;
  }
  return true;
}

bool XyzWriteOptions::Check(std::string* why) const {
  if (!ValidDelimiter(delimiter)) {
    if (why) *why = "the delimiter must be one of , ; tab or space";
    return false;
  }
  return true;
}

namespace {

// Reads the lines; every `chunk_points` points (0: all of them) go to `on_chunk` with the origin
// of the first chunk; `final_types` types each field by its values (whole reads only).
std::uint64_t ReadXyzImpl(const std::filesystem::path& path, const XyzReadOptions& options,
                          std::size_t chunk_points, bool final_types,
                          const std::function<void(PointCloud&)>& on_chunk) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(path.string() + ": " + why);
  const detail::InputFile file(path);
  if (file.size() == 0) file.Fail("empty file (expected lines of x y z ...)");
  detail::BlockReader reader(file, 0);
  PointCloud cloud;
  std::vector<std::string> names = options.columns;
  std::vector<Binding> bindings;
  std::vector<std::string_view> tokens;
  char delim = options.delimiter;
  bool normals = false, colors = false, started = false;
  std::string_view line;
  int line_no = 0;
  auto fail = [&](const std::string& m) {
    file.Fail("line " + std::to_string(line_no) + ": " + m);
  };
  std::uint64_t total = 0;
  detail::ChunkOrigin origin;
  const auto flush = [&] {
    cloud.coordinate_type = ScalarType::kFloat64;
    origin.Apply(&cloud);
    total += cloud.size();
    on_chunk(cloud);
    cloud.positions.clear();
    cloud.normals.clear();
    cloud.colors.clear();
    for (auto& f : cloud.fields) f.values.clear();
  };
  while (reader.NextLine(&line)) {
    ++line_no;
    if (Trim(line).empty()) continue;
    if (!started) {
      const char d = delim != 0 ? delim : DetectDelimiter(StripComment(line));
      Split(StripComment(line), d, &tokens);
      const bool header = !AllNumbers(tokens);
      if (IsComment(line)) {
        // A comment is the header only when it names x, y and z.
        int xyz = 0;
        for (auto t : tokens) {
          const std::string n = Lower(t);
          if (n == "x" || n == "y" || n == "z") ++xyz;
        }
        if (xyz != 3 || !names.empty()) continue;
      }
      started = true;
      delim = d;
      if (header && names.empty()) {
        for (auto t : tokens) names.emplace_back(t);
      }
      if (names.empty()) {
        Split(line, delim, &tokens);
        for (std::size_t i = 0; i < tokens.size(); ++i) {
          names.push_back(i < 3 ? std::string(1, "xyz"[i]) : "field_" + std::to_string(i));
        }
      }
      bindings = BindColumns(names, &cloud, file, &normals, &colors);
      if (header || IsComment(line)) continue;
    } else if (IsComment(line)) {
      continue;
    }
    if (chunk_points == 0 && total == 0 && cloud.positions.empty()) {
      // A whole read: the point count of text is not known up front, so estimate it from the
      // first data line.
      const std::uint64_t points = file.size() / (line.size() + 1);
      detail::CheckCloudMemory(
          file, points, detail::CloudBytes(points, cloud.fields.size(), normals, colors));
    }
    Split(line, delim, &tokens);
    if (tokens.size() != names.size()) {
      fail(std::to_string(tokens.size()) + " values for " + std::to_string(names.size()) +
           " columns");
    }
    const std::size_t i = cloud.positions.size();
    cloud.positions.emplace_back();
    if (normals) cloud.normals.emplace_back();
    if (colors) cloud.colors.emplace_back();
    for (auto& f : cloud.fields) f.values.push_back(0);
    for (std::size_t c = 0; c < tokens.size(); ++c) {
      const Binding& b = bindings[c];
      if (b.target == Target::kSkip) continue;
      double v;
      if (!detail::ParseDouble(tokens[c], &v)) {
        fail("'" + std::string(tokens[c]) + "' is not a number (column '" + names[c] + "')");
      }
      switch (b.target) {
        case Target::kPosition:
          cloud.positions[i][b.index] = v;
          break;
        case Target::kNormal:
          cloud.normals[i][b.index] = static_cast<float>(v);
          break;
        case Target::kColor:
          if (!(v >= 0 && v <= 255 && v == std::floor(v))) {
            fail("colour '" + std::string(tokens[c]) + "' is not an integer 0-255");
          }
          cloud.colors[i][b.index] = static_cast<std::uint8_t>(v);
          break;
        case Target::kField:
          cloud.fields[b.index].values[i] = v;
          break;
        default:
          break;
      }
    }
    if (!cloud.positions[i].allFinite())
      fail("point " + std::to_string(total + i) + " has a NaN or infinite coordinate");
    if (chunk_points > 0 && cloud.size() == chunk_points) flush();
  }
  if (!started) file.Fail("no data lines");
  if (final_types) {
    for (auto& f : cloud.fields) f.type = NarrowestType(f.values);
  }
  if (cloud.size() > 0 || total == 0) flush();
  return total;
}

}  // namespace

PointCloud ReadXyz(const std::filesystem::path& path, const XyzReadOptions& options) {
  PointCloud out;
  ReadXyzImpl(path, options, 0, true, [&](PointCloud& cloud) { out = std::move(cloud); });
  return out;
}

std::uint64_t ReadXyzChunks(const std::filesystem::path& path, std::size_t chunk_points,
                            const std::function<void(const PointCloud& chunk)>& on_chunk,
                            const XyzReadOptions& options) {
  return ReadXyzImpl(path, options, std::max<std::size_t>(1, chunk_points), false,
                     [&](PointCloud& chunk) { on_chunk(chunk); });
}

void WriteXyz(const std::filesystem::path& path, const PointCloud& cloud,
              const XyzWriteOptions& options) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(path.string() + ": " + why);
  cloud.Validate(path.string());
  char delim = options.delimiter;
  if (delim == 0) delim = Lower(path.extension().string()) == ".csv" ? ',' : ' ';
  tk::core::AtomicFile file(path);
  std::ostream& out = file.stream();
  std::string line;
  auto sep = [&] {
    if (!line.empty()) line += delim;
  };
  if (options.header) {
    for (const char* n : {"x", "y", "z"}) sep(), line += n;
    if (cloud.has_normals())
      for (const char* n : {"nx", "ny", "nz"}) sep(), line += n;
    if (cloud.has_colors())
      for (const char* n : {"red", "green", "blue"}) sep(), line += n;
    for (const auto& f : cloud.fields) {
      if (f.name.find(delim) != std::string::npos ||
          f.name.find_first_of(" \t\n") != std::string::npos) {
        throw Error(path.string() + ": field name '" + f.name + "' cannot be a column name");
      }
      sep(), line += f.name;
    }
    line += '\n';
    out << line;
  }
  char number[detail::kMaxNumberChars];
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    line.clear();
    for (int k = 0; k < 3; ++k) {
      sep();
      line.append(number, detail::FormatScalar(number, cloud.origin[k] + cloud.positions[i][k],
                                               ScalarType::kFloat64));
    }
    if (cloud.has_normals()) {
      for (int k = 0; k < 3; ++k) {
        sep();
        line.append(number,
                    detail::FormatScalar(number, cloud.normals[i][k], ScalarType::kFloat32));
      }
    }
    if (cloud.has_colors()) {
      for (int k = 0; k < 3; ++k) sep(), line += std::to_string(cloud.colors[i][k]);
    }
    for (const auto& f : cloud.fields) {
      sep();
      line.append(number, detail::FormatScalar(number, f.values[i], f.type));
    }
    line += '\n';
    out.write(line.data(), static_cast<std::streamsize>(line.size()));
  }
  file.Commit();
}

}  // namespace tk::io
