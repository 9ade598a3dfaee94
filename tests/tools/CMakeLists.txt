# End-to-end tests: run the real binaries (TK_BIN_DIR) on synthetic inputs.
tk_test(rockmass_tools_test
  SOURCES rockmass_tools_test.cpp ../rockmass/test_meshes.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(rockmass_tools_test curvature structplanes)
tk_test(synth_face_chessboard_tool_test
  SOURCES synth_face_chessboard_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(synth_face_chessboard_tool_test synth)
tk_test(convert_tool_test
  SOURCES convert_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(convert_tool_test convert)
tk_test(synth_tunnel_e2e_test
  SOURCES synth_tunnel_e2e_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(synth_tunnel_e2e_test synth)
tk_test(synth_roadway_e2e_test
  SOURCES synth_roadway_e2e_test.cpp
  DEPS tk_io tk_geometry nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs
  LABELS e2e)
add_dependencies(synth_roadway_e2e_test synth)
tk_test(sfm_tool_test
  SOURCES sfm_tool_test.cpp
  DEPS tk_io tk_sfm_testing nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(sfm_tool_test sfm)
tk_test(profiles_e2e_test
  SOURCES profiles_e2e_test.cpp
  DEPS tk_io tk_tunnel nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(profiles_e2e_test synth profiles convert)
tk_test(sfm_face_e2e_test
  SOURCES sfm_face_e2e_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(sfm_face_e2e_test synth match sfm)
tk_test(poisson_tool_test
  SOURCES poisson_tool_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(poisson_tool_test poisson)
tk_test(report_tool_test
  SOURCES report_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs
  LABELS e2e)
add_dependencies(report_tool_test report convert traces)
tk_test(workflows_test
  SOURCES workflows_test.cpp
  DEPS nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(workflows_test synth curvature structplanes report)
tk_test(traces_blastrules_test
  SOURCES traces_blastrules_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(traces_blastrules_test synth curvature structplanes traces blastrules)
tk_test(roadway_twin_e2e_test
  SOURCES roadway_twin_e2e_test.cpp
  DEPS tk_io tk_geometry nlohmann_json::nlohmann_json opencv_core opencv_imgproc opencv_imgcodecs
  LABELS e2e)
add_dependencies(roadway_twin_e2e_test synth fuse regiongrow orthoview twin)
tk_test(segment_e2e_test
  SOURCES segment_e2e_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(segment_e2e_test synth segment profiles)
if(TK_WITH_TORCH)
  target_compile_definitions(segment_e2e_test PRIVATE TK_HAVE_TORCH=1)
endif()
tk_test(densify_tool_test
  SOURCES densify_tool_test.cpp
  DEPS tk_io nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs opencv_features2d
  LABELS e2e)
add_dependencies(densify_tool_test densify)
tk_test(densify_face_e2e_test
  SOURCES densify_face_e2e_test.cpp
  DEPS tk_io tk_mvs nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(densify_face_e2e_test synth match sfm densify)
tk_test(face_chain_e2e_test
  SOURCES face_chain_e2e_test.cpp
  DEPS tk_io tk_geometry tk_mvs tk_rockmass nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(face_chain_e2e_test synth match sfm densify poisson curvature structplanes traces)
tk_test(crash_safe_outputs_test
  SOURCES crash_safe_outputs_test.cpp
  LABELS e2e)
add_dependencies(crash_safe_outputs_test convert synth profiles)
tk_test(thread_count_test
  SOURCES thread_count_test.cpp ../rockmass/test_meshes.cpp
  DEPS tk_io tk_sfm_testing nlohmann_json::nlohmann_json
  LABELS e2e)
add_dependencies(thread_count_test convert synth profiles curvature structplanes sfm enhance calibrate traces
  blastrules report fuse regiongrow orthoview twin segment)
if(TK_WITH_TORCH)
  target_compile_definitions(thread_count_test PRIVATE TK_HAVE_TORCH=1)
endif()
tk_test(bad_photos_e2e_test
  SOURCES bad_photos_e2e_test.cpp
  DEPS tk_io tk_geometry nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs opencv_imgproc
  LABELS e2e)
add_dependencies(bad_photos_e2e_test synth match sfm densify)
