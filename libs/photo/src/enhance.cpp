#include "tk/photo/enhance.hpp"

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/features2d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tk/core/atomic_file.hpp"
#include "tk/core/error.hpp"
#include "tk/core/parallel.hpp"
#include "tk/photo/calibrate.hpp"

namespace tk::photo {
namespace {

cv::Mat Luminance(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat grey;
  cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

int CountSift(const cv::Mat& grey, int max_features) {
  cv::Ptr<cv::SIFT> sift = cv::SIFT::create(std::max(0, max_features));
  std::vector<cv::KeyPoint> keypoints;
  sift->detect(grey, keypoints);
  return static_cast<int>(keypoints.size());
}

cv::Mat Equalize(const cv::Mat& channel, const EnhanceOptions& o) {
  cv::Mat out;
  if (o.equalization == Equalization::kGlobal) {
    cv::equalizeHist(channel, out);
  } else if (o.equalization == Equalization::kClahe) {
    cv::Ptr<cv::CLAHE> clahe =
        cv::createCLAHE(o.clahe_clip_limit, cv::Size(o.clahe_tiles, o.clahe_tiles));
    clahe->apply(channel, out);
  } else {
    out = channel;
  }
  return out;
}

}  // namespace

bool EnhanceOptions::Check(std::string* why) const {
  auto fail = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (!(clahe_clip_limit > 0)) return fail("--clahe-clip must be > 0");
  if (clahe_tiles < 1 || clahe_tiles > 64) return fail("--clahe-tiles must be in [1, 64]");
  if (bilateral_d_px > 51) return fail("--bilateral-d above 51 px is impractically slow");
  if (!(bilateral_sigma_color > 0)) return fail("--sigma-color must be > 0");
  if (!(bilateral_sigma_space_px > 0)) return fail("--sigma-space must be > 0");
  if (bilateral_d_px <= 0 && bilateral_sigma_space_px > 25) {
    return fail("--bilateral-d <= 0 takes the diameter from --sigma-space; above 25 px that is "
                "impractically slow, give --bilateral-d");
  }
  if (sift_max_features < 0) return fail("--sift-max-features must be >= 0");
  return true;
}

std::vector<EnhanceImageStats> RunEnhance(const EnhanceOptions& options,
                                          const std::vector<ImageInput>& images,
                                          const std::filesystem::path& output_dir,
                                          core::Progress& progress) {
  std::string why;
  if (!options.Check(&why)) throw UsageError(why);
  RefuseOutputOverInputs(images, output_dir);
  std::vector<EnhanceImageStats> stats(images.size());
  core::AtomicDirectory out(output_dir);
  progress.Start("enhance", images.size());
  core::ParallelFor(0, static_cast<std::int64_t>(images.size()), [&](std::int64_t i) {
    const ImageInput& im = images[static_cast<std::size_t>(i)];
    cv::Mat src = cv::imread(im.path.string(), cv::IMREAD_UNCHANGED);
    if (src.empty()) throw Error("cannot read image '" + im.path.string() + "'");
    if (src.depth() != CV_8U) {
      throw Error("image '" + im.path.string() + "' is not 8-bit (histogram equalisation and the "
                  "bilateral filter here take 8-bit grey or colour images)");
    }
    cv::Mat alpha;
    if (src.channels() == 4) {
      cv::extractChannel(src, alpha, 3);
      cv::cvtColor(src, src, cv::COLOR_BGRA2BGR);
    }
    EnhanceImageStats& s = stats[static_cast<std::size_t>(i)];
    s.name = im.name;
    s.width = src.cols;
    s.height = src.rows;
    s.channels = src.channels();
    const cv::Mat lum_before = Luminance(src);
    cv::Scalar mean, sd;
    cv::meanStdDev(lum_before, mean, sd);
    s.mean_before = mean[0];
    s.std_before = sd[0];

    cv::Mat equalized;
    if (src.channels() == 1) {
      equalized = Equalize(src, options);
    } else {
      cv::Mat ycrcb;
      cv::cvtColor(src, ycrcb, cv::COLOR_BGR2YCrCb);
      std::vector<cv::Mat> planes;
      cv::split(ycrcb, planes);
      planes[0] = Equalize(planes[0], options);
      cv::merge(planes, ycrcb);
      cv::cvtColor(ycrcb, equalized, cv::COLOR_YCrCb2BGR);
    }
    cv::Mat result;
    if (options.bilateral) {
      cv::bilateralFilter(equalized, result, options.bilateral_d_px, options.bilateral_sigma_color,
                          options.bilateral_sigma_space_px);
    } else {
      result = equalized;
    }
    const cv::Mat lum_after = Luminance(result);
    cv::meanStdDev(lum_after, mean, sd);
    s.mean_after = mean[0];
    s.std_after = sd[0];
    if (options.count_sift) {
      s.sift_before = CountSift(lum_before, options.sift_max_features);
      s.sift_after = CountSift(lum_after, options.sift_max_features);
    }
    if (!alpha.empty()) {
      cv::Mat bgra;
      cv::cvtColor(result, bgra, cv::COLOR_BGR2BGRA);
      cv::insertChannel(alpha, bgra, 3);
      result = bgra;
    }
    if (!cv::imwrite((out.path() / im.name).string(), result)) {
      throw Error("cannot write '" + (output_dir / im.name).string() + "'");
    }
    progress.Advance();
  });
  progress.Finish();
  out.Commit();
  return stats;
}

std::string EnhanceResultsJsonText(const std::vector<EnhanceImageStats>& stats,
                                   const EnhanceOptions& options) {
  nlohmann::json j;
  nlohmann::json rows = nlohmann::json::array();
  long before = 0, after = 0;
  for (const auto& s : stats) {
    nlohmann::json r = {{"image", s.name},
                        {"width", s.width},
                        {"height", s.height},
                        {"channels", s.channels},
                        {"luminance_mean_before", s.mean_before},
                        {"luminance_std_before", s.std_before},
                        {"luminance_mean_after", s.mean_after},
                        {"luminance_std_after", s.std_after}};
    if (options.count_sift) {
      r["sift_keypoints_before"] = s.sift_before;
      r["sift_keypoints_after"] = s.sift_after;
      before += s.sift_before;
      after += s.sift_after;
    }
    rows.push_back(r);
  }
  j["images"] = rows;
  j["count"] = stats.size();
  if (options.count_sift) {
    j["sift_keypoints_before_total"] = before;
    j["sift_keypoints_after_total"] = after;
  }
  return j.dump();
}

}  // namespace tk::photo
