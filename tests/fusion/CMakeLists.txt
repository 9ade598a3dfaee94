tk_test(fusion_test
  SOURCES homography_test.cpp regiongrow_test.cpp twin_inputs_test.cpp
  DEPS tk_fusion opencv_core opencv_calib3d nlohmann_json::nlohmann_json
  LABELS unit)
