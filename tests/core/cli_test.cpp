#include "tk/core/cli.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tk/core/error.hpp"
#include "tk/testing/temp_dir.hpp"

namespace tk::core {
namespace {

// Parses a command line given as words (argv[0] included).
bool ParseWords(ToolApp& app, std::vector<std::string> words) {
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  return app.Parse(static_cast<int>(argv.size()), argv.data());
}

TEST(ToolApp, CommonOptionsAreParsed) {
  ToolApp app("demo", "A demo tool");
  double radius_m = 0.1;
  app.cli().add_option("--radius", radius_m, "Neighbourhood radius [m]");
  ASSERT_TRUE(ParseWords(app, {"demo", "--threads", "1", "--seed", "5", "--radius", "0.3", "-q"}));
  EXPECT_EQ(app.common().threads, 1);
  EXPECT_EQ(app.common().seed, 5u);
  EXPECT_TRUE(app.common().quiet);
  EXPECT_DOUBLE_EQ(radius_m, 0.3);
  const auto& params = app.report().document()["parameters"];
  EXPECT_DOUBLE_EQ(params["radius"].get<double>(), 0.3);
  EXPECT_EQ(params["seed"], 5);
}

TEST(ToolApp, OptionsOfTwoValuesAreListsInTheReport) {
  for (const bool given : {false, true}) {
    ToolApp app("demo", "A demo tool");
    std::pair<double, double> range{0.7, 1.4};
    app.cli().add_option("--range", range, "a range")->default_str("[0.7,1.4]");
    std::vector<std::string> words = {"demo"};
    if (given) words.insert(words.end(), {"--range", "0.5", "2"});
    ASSERT_TRUE(ParseWords(app, words));
    const auto& r = app.report().document()["parameters"]["range"];
    ASSERT_TRUE(r.is_array()) << r.dump();
    ASSERT_EQ(r.size(), 2u);
    EXPECT_DOUBLE_EQ(r[0].get<double>(), given ? 0.5 : 0.7);
    EXPECT_DOUBLE_EQ(r[1].get<double>(), given ? 2.0 : 1.4);
  }
}

TEST(ToolApp, UnknownOptionIsAUsageError) {
  ToolApp app("demo", "A demo tool");
  try {
    ParseWords(app, {"demo", "--no-such-option"});
    FAIL() << "expected a usage error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kUsageError);
    EXPECT_NE(std::string(e.what()).find("--help"), std::string::npos);
  }
}

TEST(ToolApp, HelpAndVersionReturnFalse) {
  ToolApp a("demo", "A demo tool");
  EXPECT_FALSE(ParseWords(a, {"demo", "--help"}));
  ToolApp b("demo", "A demo tool");
  EXPECT_FALSE(ParseWords(b, {"demo", "--version"}));
}

TEST(ToolApp, JsonConfigUsesLongNamesAndFlagsWin) {
  tk::testing::TempDir dir;
  tk::testing::WriteBytes(dir / "c.json", R"({"radius": 0.7, "k": 12, "seed": 3})");
  ToolApp app("demo", "A demo tool");
  double radius_m = 0.1;
  int k = 50;
  app.cli().add_option("--radius", radius_m, "radius");
  app.cli().add_option("--k", k, "neighbours");
  ASSERT_TRUE(ParseWords(app, {"demo", "--config", (dir / "c.json").string(), "--k", "20"}));
  EXPECT_DOUBLE_EQ(radius_m, 0.7);
  EXPECT_EQ(k, 20);  // command line wins
  EXPECT_EQ(app.common().seed, 3u);
}

TEST(ToolApp, BadConfigIsADataErrorNamingTheProblem) {
  tk::testing::TempDir dir;
  tk::testing::WriteBytes(dir / "c.json", "{not json");
  ToolApp app("demo", "A demo tool");
  try {
    ParseWords(app, {"demo", "--config", (dir / "c.json").string()});
    FAIL() << "expected tk::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(e.what()).find("JSON"), std::string::npos) << e.what();
  }
  ToolApp missing("demo", "A demo tool");
  EXPECT_THROW(ParseWords(missing, {"demo", "--config", (dir / "none.json").string()}), Error);
}

TEST(RunTool, MapsExceptionsToExitCodes) {
  EXPECT_EQ(RunTool("demo", [] { return 0; }), 0);
  EXPECT_EQ(RunTool("demo", []() -> int { throw Error("bad file"); }), 1);
  EXPECT_EQ(RunTool("demo", []() -> int { throw UsageError("bad flag"); }), 2);
  EXPECT_EQ(RunTool("demo", []() -> int { throw std::runtime_error("oops"); }), 1);
}

}  // namespace
}  // namespace tk::core
