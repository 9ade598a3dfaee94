// Image inputs shared by calibrate, enhance and match: files and folders expanded into a sorted
// list of images with the names they carry into outputs (docs/cli.md).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace tk::photo {

struct ImageInput {
  std::filesystem::path path;  // as found on disk
  std::string name;            // relative to its folder argument, or the file's base name
};

// True for the extensions OpenCV reads that these tools accept (.png .jpg .jpeg .tif .tiff
// .bmp .pgm .ppm .webp, any case).
bool IsImagePath(const std::filesystem::path& path);

// Expands each argument: a folder gives its images (not recursive) sorted by name, a file is
// taken as is (whatever its extension; reading decides). Throws tk::Error naming the argument
// when it does not exist, when a folder holds no image, when the whole list is empty, or when two
// inputs would get the same name.
std::vector<ImageInput> ExpandImageInputs(const std::vector<std::string>& arguments);

}  // namespace tk::photo
