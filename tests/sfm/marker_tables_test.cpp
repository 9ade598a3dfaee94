// The detections and control-point CSVs: rows read as written, extra columns ignored, and every
// malformed file refused naming the file and the line.
#include <gtest/gtest.h>

#include "tk/core/error.hpp"
#include "tk/sfm/marker_tables.hpp"
#include "tk/testing/temp_dir.hpp"

namespace {

using namespace tk::sfm;

template <typename Read>
std::string ErrorOf(const std::filesystem::path& path, const std::string& bytes, Read read) {
  tk::testing::WriteBytes(path, bytes);
  try {
    read(path);
  } catch (const tk::Error& e) {
    return e.what();
  }
  return "";
}

TEST(MarkerTables, ReadTheRowsAsWritten) {
  tk::testing::TempDir dir;
  tk::testing::WriteBytes(dir / "d.csv", "image,id,x,y,score\na.jpg,M1,10.5,20.25,0.9\nb.jpg,M2,1e3,-4,1\n");
  const auto d = ReadMarkerDetections(dir / "d.csv");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].image, "a.jpg");
  EXPECT_EQ(d[0].id, "M1");
  EXPECT_EQ(d[0].pixel, Eigen::Vector2d(10.5, 20.25));
  EXPECT_EQ(d[1].pixel, Eigen::Vector2d(1000, -4));
  tk::testing::WriteBytes(dir / "c.csv", "id,x,y,z\nM1,1,2,3\r\nM2,-0.5,0,12.75\n");
  const auto c = ReadControlPoints(dir / "c.csv");
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[1].id, "M2");
  EXPECT_EQ(c[1].position, Eigen::Vector3d(-0.5, 0, 12.75));
}

TEST(MarkerTables, MalformedFilesNameTheFileAndLine) {
  tk::testing::TempDir dir;
  const auto d = dir / "d.csv";
  const std::string file = d.string();
  EXPECT_NE(ErrorOf(d, "a.jpg,M1,1,2\n", ReadMarkerDetections).find(file), std::string::npos);
  EXPECT_NE(ErrorOf(d, "image,id,x,y\na.jpg,M1,1,nan\n", ReadMarkerDetections).find(file + ":2"),
            std::string::npos);
  EXPECT_NE(ErrorOf(d, "image,id,x,y\na.jpg,M1,1\n", ReadMarkerDetections).find(file), std::string::npos);
  const auto c = dir / "c.csv";
  EXPECT_NE(ErrorOf(c, "id,x,y,z\nM1,1,2,3\nM2,1,two,3\n", ReadControlPoints).find(c.string() + ":3 (M2)"),
            std::string::npos);
  EXPECT_NE(ErrorOf(c, "", ReadControlPoints).find(c.string()), std::string::npos);
}

}  // namespace
