// Interop check shared by the sfm end-to-end tests: `colmap model_analyzer` on our model folder
// counts what our report says.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "../io/colmap_cli.hpp"

namespace tk::testing {

// `results` is the sfm report's "results" object of the model in `model_dir`. Call only when
// FindColmap() is not empty.
inline void ExpectModelAnalyzerAgrees(const std::filesystem::path& model_dir,
                                      const nlohmann::json& results,
                                      const std::filesystem::path& log_path) {
  const auto run = RunColmap({"model_analyzer", "--path", model_dir.string()}, log_path);
  ASSERT_EQ(run.exit_code, 0) << run.log;
  const auto counts = ParseModelAnalyzerLog(run.log);
  for (const char* label : {"Cameras", "Images", "Registered images", "Points", "Observations",
                            "Mean track length", "Mean reprojection error"}) {
    ASSERT_EQ(counts.count(label), 1u) << label << " missing in:\n" << run.log;
  }
  EXPECT_EQ(counts.at("Cameras"), static_cast<double>(results["cameras"].size()));
  // Our model folder holds the registered images only.
  EXPECT_EQ(counts.at("Images"), results["images_registered"].get<double>());
  EXPECT_EQ(counts.at("Registered images"), results["images_registered"].get<double>());
  EXPECT_EQ(counts.at("Points"), results["points3D"].get<double>());
  EXPECT_EQ(counts.at("Observations"), results["observations"].get<double>());
  // model_analyzer prints 6 significant digits.
  EXPECT_NEAR(counts.at("Mean track length"), results["mean_track_length"].get<double>(), 1e-5);
  EXPECT_NEAR(counts.at("Mean reprojection error"), results["mean_point_error_px"].get<double>(),
              1e-5);
}

}  // namespace tk::testing
