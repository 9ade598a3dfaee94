#include "tk/photo/image_list.hpp"

#include <algorithm>
#include <cctype>
#include <map>

#include "tk/core/error.hpp"

namespace tk::photo {

bool IsImagePath(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  static const char* const kExtensions[] = {".png", ".jpg",  ".jpeg", ".tif", ".tiff",
                                            ".bmp", ".pgm",  ".ppm",  ".webp"};
  return std::any_of(std::begin(kExtensions), std::end(kExtensions),
                     [&](const char* e) { return ext == e; });
}

std::vector<ImageInput> ExpandImageInputs(const std::vector<std::string>& arguments) {
  std::vector<ImageInput> out;
  for (const auto& arg : arguments) {
    const std::filesystem::path p(arg);
    std::error_code ec;
    if (std::filesystem::is_directory(p, ec)) {
      std::vector<ImageInput> found;
      for (const auto& entry : std::filesystem::directory_iterator(p, ec)) {
        if (entry.is_regular_file() && IsImagePath(entry.path())) {
          found.push_back({entry.path(), entry.path().filename().string()});
        }
      }
      if (ec) throw Error("cannot list folder '" + arg + "': " + ec.message());
      if (found.empty()) throw Error("folder '" + arg + "' holds no image (.png, .jpg, .tif, ...)");
      std::sort(found.begin(), found.end(),
                [](const ImageInput& a, const ImageInput& b) { return a.name < b.name; });
      out.insert(out.end(), found.begin(), found.end());
    } else if (std::filesystem::exists(p, ec)) {
      out.push_back({p, p.filename().string()});
    } else {
      throw Error("image '" + arg + "' does not exist");
    }
  }
  if (out.empty()) throw Error("no input images");
  std::map<std::string, std::string> seen;
  for (const auto& in : out) {
    auto [it, fresh] = seen.emplace(in.name, in.path.string());
    if (!fresh) {
      throw Error("two inputs have the name '" + in.name + "': '" + it->second + "' and '" +
                  in.path.string() + "'");
    }
  }
  return out;
}

}  // namespace tk::photo
