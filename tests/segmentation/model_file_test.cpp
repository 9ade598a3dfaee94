// model.json: what train writes, predict reads back; every broken part is refused naming the file.
#include <gtest/gtest.h>

#include "tk/core/error.hpp"
#include "tk/segmentation/model_file.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using namespace tk::segmentation;
using nlohmann::json;

json ValidModel() {
  NetworkOptions network;
  network.classes = ClassTable::Tunnel().size();
  json j;
  j["format"] = kSegmentModelFormat;
  j["format_version"] = kSegmentModelFormatVersion;
  j["architecture"] = NetworkJson(network);
  j["classes"] = ClassesJson(ClassTable::Tunnel());
  j["label_field"] = "class";
  j["blocks"] = BlocksJson(BlockOptions{});
  j["weights"] = "weights.bin";
  j["training"] = {{"radius_estimate_m", 2.5}};
  return j;
}

std::string ErrorOf(const tk::testing::TempDir& dir, const json& j) {
  tk::testing::WriteBytes(dir / "model.json", j.dump());
  try {
    ReadSegmentModel(dir.path());
  } catch (const tk::Error& e) {
    return e.what();
  }
  return "";
}

TEST(SegmentModelFile, ReadsBackWhatItWrites) {
  tk::testing::TempDir dir;
  tk::testing::WriteBytes(dir / "model.json", ValidModel().dump());
  const SegmentModel m = ReadSegmentModel(dir.path());
  EXPECT_EQ(NetworkJson(m.network), ValidModel()["architecture"]);
  EXPECT_EQ(ClassesJson(m.classes), ValidModel()["classes"]);
  EXPECT_EQ(BlocksJson(m.blocks), ValidModel()["blocks"]);
  EXPECT_EQ(m.label_field, "class");
  EXPECT_DOUBLE_EQ(m.radius_m, 2.5);
  EXPECT_EQ(m.weights, dir / "weights.bin");
}

TEST(SegmentModelFile, TheWallResidualInputTravelsWithTheModel) {
  tk::testing::TempDir dir;
  json j = ValidModel();
  NetworkOptions network;
  network.classes = ClassTable::Tunnel().size();
  network.extra_inputs = 1;
  GeometricOptions fit;
  fit.slab_m = 0.75;
  fit.threshold_m = 0.08;
  j["architecture"] = NetworkJson(network);
  j["inputs"] = InputsJson(fit);
  tk::testing::WriteBytes(dir / "model.json", j.dump());
  const SegmentModel m = ReadSegmentModel(dir.path());
  EXPECT_EQ(m.network.extra_inputs, 1);
  ASSERT_TRUE(m.wall_residual.has_value());
  EXPECT_DOUBLE_EQ(m.wall_residual->slab_m, 0.75);
  EXPECT_DOUBLE_EQ(m.wall_residual->threshold_m, 0.08);
  EXPECT_EQ(InputsJson(m.wall_residual), j["inputs"]);
  // A model of the paper's network (no "inputs", no "extra_inputs") reads as three channels.
  const SegmentModel plain = [&] {
    json p = ValidModel();
    p["architecture"].erase("extra_inputs");
    tk::testing::WriteBytes(dir / "model.json", p.dump());
    return ReadSegmentModel(dir.path());
  }();
  EXPECT_EQ(plain.network.InputChannels(), 3);
  EXPECT_FALSE(plain.wall_residual.has_value());
  // The channel count and the inputs entry must agree; the fit's options are checked.
  json bad = j;
  bad.erase("inputs");
  EXPECT_NE(ErrorOf(dir, bad).find("extra_inputs 1 does not match the inputs entry"), std::string::npos);
  bad = j;
  bad["inputs"]["wall_residual_fit"]["threshold_m"] = -0.1;
  EXPECT_NE(ErrorOf(dir, bad).find("inputs.wall_residual_fit: geometric: --threshold must be > 0"), std::string::npos);
}

TEST(SegmentModelFile, BrokenPartsAreNamed) {
  tk::testing::TempDir dir;
  const std::string file = (dir / "model.json").string();
  EXPECT_NE(ErrorOf(dir, json::array()).find(file + ": not a tunnelkit-segment-model file"), std::string::npos);
  json j = ValidModel();
  j["format_version"] = 2;
  EXPECT_NE(ErrorOf(dir, j).find("format_version 2, this build reads 1"), std::string::npos);
  j = ValidModel();
  j["weights"] = "../elsewhere/weights.bin";
  EXPECT_NE(ErrorOf(dir, j).find("'weights' must name a file inside the model folder"), std::string::npos);
  j = ValidModel();
  j["weights"] = 7;
  EXPECT_NE(ErrorOf(dir, j).find(file + ": bad model file"), std::string::npos);
  j = ValidModel();
  j["classes"] = json::object();
  EXPECT_NE(ErrorOf(dir, j).find("'classes' is not an array"), std::string::npos);
  j = ValidModel();
  j["classes"].erase(0);
  EXPECT_NE(ErrorOf(dir, j).find("class ids must be 0..n-1 in order"), std::string::npos);
  j = ValidModel();
  j["architecture"]["classes"] = 2;
  EXPECT_NE(ErrorOf(dir, j).find(file + ":"), std::string::npos);
  j = ValidModel();
  j["training"]["radius_estimate_m"] = -1.0;
  EXPECT_NE(ErrorOf(dir, j).find("radius_estimate_m must be a positive number"), std::string::npos);
  j = ValidModel();
  j.erase("blocks");
  EXPECT_NE(ErrorOf(dir, j).find(file + ": bad model file"), std::string::npos);
  std::filesystem::remove(dir / "model.json");
  try {
    ReadSegmentModel(dir.path());
    ADD_FAILURE() << "a folder without model.json was read";
  } catch (const tk::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read the model"), std::string::npos);
  }
}

}  // namespace
