#include "tk/core/run_report.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "tk/testing/temp_dir.hpp"

namespace tk::core {
namespace {

TEST(RunReport, WritesTheContractFields) {
  tk::testing::TempDir dir;
  tk::testing::WriteBytes(dir / "in.ply", "12345");
  RunReport report("demo");
  report.AddInput(dir / "in.ply");
  report.SetSeed(9);
  report.AddWarning("careful");
  { StageTimer t(report, "load"); }
  report.results()["count"] = 3;
  report.Write(dir / "r.json");

  std::ifstream in(dir / "r.json");
  const auto doc = nlohmann::json::parse(in);
  EXPECT_EQ(doc["schema_version"], kReportSchemaVersion);
  EXPECT_EQ(doc["tool"], "demo");
  EXPECT_TRUE(doc.contains("version"));
  EXPECT_TRUE(doc.contains("git"));
  EXPECT_EQ(doc["inputs"][0]["bytes"], 5);
  EXPECT_EQ(doc["seed"], 9);
  EXPECT_EQ(doc["warnings"][0], "careful");
  EXPECT_EQ(doc["stages"][0]["name"], "load");
  EXPECT_GE(doc["stages"][0]["seconds"].get<double>(), 0.0);
  EXPECT_EQ(doc["results"]["count"], 3);
}

}  // namespace
}  // namespace tk::core
