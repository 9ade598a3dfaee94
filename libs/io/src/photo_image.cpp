#include "tk/io/photo_image.hpp"

#include <cstdint>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "tk/core/error.hpp"

namespace tk::io {

cv::Mat ReadPhoto(const std::filesystem::path& path, PhotoChannels channels) {
  const int colour = channels == PhotoChannels::kGrey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR;
  cv::Mat img =
      cv::imread(path.string(), colour | cv::IMREAD_ANYDEPTH | cv::IMREAD_IGNORE_ORIENTATION);
  if (img.empty()) throw Error("cannot read image '" + path.string() + "'");
  if (img.depth() == CV_16U) {
    cv::Mat eight;
    img.convertTo(eight, CV_8U, 255.0 / 65535.0);
    return eight;
  }
  if (img.depth() != CV_8U) {
    // Float or signed images: OpenCV's own conversion, as before.
    img = cv::imread(path.string(), colour | cv::IMREAD_IGNORE_ORIENTATION);
    if (img.empty()) throw Error("cannot read image '" + path.string() + "'");
  }
  return img;
}

namespace {

// Reads an unsigned integer of `bytes` bytes at `at` in `s`, little or big endian.
bool ReadUint(const std::string& s, std::size_t at, int bytes, bool little, std::uint32_t* out) {
  if (at + static_cast<std::size_t>(bytes) > s.size()) return false;
  std::uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) {
    const auto b =
        static_cast<std::uint8_t>(s[at + static_cast<std::size_t>(little ? bytes - 1 - i : i)]);
    v = (v << 8) | b;
  }
  *out = v;
  return true;
}

// The Orientation tag (0x0112) of IFD0 in a TIFF block (the EXIF payload after "Exif\0\0").
int TiffOrientation(const std::string& tiff) {
  if (tiff.size() < 8) return 0;
  const bool little = tiff[0] == 'I' && tiff[1] == 'I';
  if (!little && !(tiff[0] == 'M' && tiff[1] == 'M')) return 0;
  std::uint32_t ifd = 0, count = 0;
  if (!ReadUint(tiff, 4, 4, little, &ifd) || !ReadUint(tiff, ifd, 2, little, &count)) return 0;
  for (std::uint32_t e = 0; e < count; ++e) {
    const std::size_t entry = ifd + 2 + 12 * static_cast<std::size_t>(e);
    std::uint32_t tag = 0, type = 0, value = 0;
    if (!ReadUint(tiff, entry, 2, little, &tag) || !ReadUint(tiff, entry + 2, 2, little, &type))
      return 0;
    if (tag != 0x0112) continue;
    constexpr std::uint32_t kShort = 3;
    if (type != kShort || !ReadUint(tiff, entry + 8, 2, little, &value)) return 0;
    return value >= 1 && value <= 8 ? static_cast<int>(value) : 0;
  }
  return 0;
}

}  // namespace

int JpegExifOrientation(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  unsigned char soi[2] = {0, 0};
  if (!in.read(reinterpret_cast<char*>(soi), 2) || soi[0] != 0xFF || soi[1] != 0xD8) return 0;
  // Segments before the image data: marker (FF xx), big-endian length (including itself), payload.
  for (int segment = 0; segment < 32; ++segment) {
    unsigned char head[4];
    if (!in.read(reinterpret_cast<char*>(head), 4) || head[0] != 0xFF) return 0;
    const int marker = head[1];
    const int length = (head[2] << 8) | head[3];
    if (marker == 0xDA || marker == 0xD9 || length < 2) return 0;  // start of scan / end
    std::string payload(static_cast<std::size_t>(length - 2), '\0');
    if (!in.read(payload.data(), static_cast<std::streamsize>(payload.size()))) return 0;
    if (marker == 0xE1 && payload.compare(0, 6, std::string("Exif\0\0", 6)) == 0) {
      return TiffOrientation(payload.substr(6));
    }
  }
  return 0;
}

}  // namespace tk::io
