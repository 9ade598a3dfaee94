# End-to-end tests of calibrate, enhance and match (run the binaries on synthetic data).
tk_test(photo_tools_test
  SOURCES calibrate_tool_test.cpp enhance_tool_test.cpp match_tool_test.cpp face_match_test.cpp
          real_pair_match_test.cpp wedge_scene.cpp
  DEPS tk_io tk_photo nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs
       opencv_calib3d opencv_features2d
  LABELS e2e)
add_dependencies(photo_tools_test calibrate enhance match synth)

# Unit tests of the two-view verification (essential matrix refinement, seeded RANSAC).
tk_test(photo_two_view_test
  SOURCES two_view_test.cpp
  DEPS tk_photo
  LABELS unit)

# Unit tests of the printed-target detector (ArUco markers rendered under known poses).
tk_test(photo_marker_detect_test
  SOURCES marker_detect_test.cpp
  DEPS tk_photo opencv_core opencv_aruco
  LABELS unit)

# Unit tests of the exact matcher's dot-product kernels (portable and AVX2).
tk_test(photo_descriptor_dots_test
  SOURCES descriptor_dots_test.cpp
  DEPS tk_photo
  LABELS unit)
