// The OpenCV side of the report page: image data URIs (thumbnails) and the PNG summary.
#include <algorithm>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/report/html.hpp"
#include "tk/report/report_page.hpp"

namespace tk::report {
namespace fs = std::filesystem;
namespace {

const cv::Scalar kInk(40, 40, 40);
const cv::Scalar kMissing(40, 40, 170);  // BGR: dark red
const cv::Scalar kDone(40, 120, 40);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw tk::Error("cannot read '" + path.string() + "'");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// putText draws ASCII only: degree and superscript signs become plain letters.
std::string Ascii(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      out += s[i];
    } else if (s.compare(i, 2, "\xc2\xb0") == 0) {
      out += " deg";
      ++i;
    } else if (s.compare(i, 2, "\xc2\xb2") == 0) {
      out += "2";
      ++i;
    } else if ((c & 0xE0) == 0xC0) {
      ++i;
    } else if ((c & 0xF0) == 0xE0) {
      i += 2;
    }
  }
  return out;
}

void Text(cv::Mat& img, const std::string& s, int x, int y, double scale, cv::Scalar colour,
          int thickness = 1) {
  cv::putText(img, Ascii(s), {x, y}, kFont, scale, colour, thickness, cv::LINE_AA);
}

}  // namespace

std::string ImageDataUri(const fs::path& path, int max_px) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  const std::string mime = ext == ".png" ? "image/png" : "image/jpeg";
  std::string bytes = ReadBytes(path);
  if (max_px > 0) {
    const cv::Mat img = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, bytes.data()),
                                     cv::IMREAD_COLOR);
    if (img.empty()) throw tk::Error("'" + path.string() + "' is not an image OpenCV reads");
    if (std::max(img.cols, img.rows) > max_px) {
      const double s = static_cast<double>(max_px) / std::max(img.cols, img.rows);
      cv::Mat small;
      cv::resize(img, small, {}, s, s, cv::INTER_AREA);
      std::vector<unsigned char> jpg;
      cv::imencode(".jpg", small, jpg, {cv::IMWRITE_JPEG_QUALITY, 85});
      return "data:image/jpeg;base64," + Base64(jpg.data(), jpg.size());
    }
  }
  return "data:" + mime + ";base64," + Base64(bytes.data(), bytes.size());
}

void WriteReportSummaryPng(const fs::path& path, const ReportPage& page) {
  constexpr int kWidth = 1600, kMargin = 30, kLine = 24;
  // Text column: steps and highlights; figure strip below: the first figure of each section.
  std::vector<std::pair<std::string, cv::Scalar>> lines;
  for (const auto& s : page.steps) {
    lines.emplace_back(s.tool + ": " + (s.run ? s.summary : "not run"), s.run ? kDone : kMissing);
  }
  lines.emplace_back("", kInk);
  for (const auto& s : page.sections) {
    lines.emplace_back("# " + s.title + (s.run ? "" : ": not run"), s.run ? kInk : kMissing);
    for (const auto& h : s.highlights) {
      lines.emplace_back("    " + h.label + ": " + h.value,
                         h.value == "not reported" || h.value.rfind("not run", 0) == 0 ? kMissing
                                                                                       : kInk);
    }
  }
  std::vector<cv::Mat> figures;
  for (const auto& s : page.sections) {
    for (std::size_t i = 0; i < s.figures.size() && i < 2; ++i) {
      cv::Mat f = cv::imread(s.figures[i].string(), cv::IMREAD_COLOR);
      if (f.empty()) continue;
      const double scale = 360.0 / std::max(f.cols, f.rows);
      cv::resize(f, f, {}, scale, scale, cv::INTER_AREA);
      figures.push_back(f);
    }
  }
  const int per_row = 4, tile = 380;
  const int fig_rows = static_cast<int>((figures.size() + per_row - 1) / per_row);
  const int columns = lines.size() > 40 ? 2 : 1;
  const int text_rows = static_cast<int>((lines.size() + columns - 1) / columns);
  const int height = kMargin * 2 + 50 + text_rows * kLine + fig_rows * tile + 20;
  cv::Mat img(height, kWidth, CV_8UC3, cv::Scalar(255, 255, 255));
  Text(img, page.title, kMargin, kMargin + 24, 0.9, kInk, 2);
  int y0 = kMargin + 60;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const int col = static_cast<int>(i) / text_rows, row = static_cast<int>(i) % text_rows;
    std::string text = lines[i].first;
    if (text.size() > static_cast<std::size_t>(columns == 2 ? 64 : 130)) {
      text = text.substr(0, columns == 2 ? 61 : 127) + "...";
    }
    Text(img, text, kMargin + col * (kWidth / 2), y0 + row * kLine, 0.55, lines[i].second);
  }
  const int fy = y0 + text_rows * kLine;
  for (std::size_t i = 0; i < figures.size(); ++i) {
    const int x = kMargin + static_cast<int>(i % per_row) * tile;
    const int y = fy + static_cast<int>(i / per_row) * tile;
    const cv::Mat& f = figures[i];
    if (x + f.cols <= kWidth && y + f.rows <= height) f.copyTo(img(cv::Rect(x, y, f.cols, f.rows)));
  }
  std::vector<unsigned char> bytes;
  if (!cv::imencode(".png", img, bytes)) throw tk::Error("cannot encode PNG for '" + path.string() + "'");
  core::WriteFileAtomically(path, [&](std::ostream& out) {
    out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

}  // namespace tk::report
