tk_test(segmentation_test
  SOURCES segmentation_test.cpp
  DEPS tk_segmentation
  LABELS unit)
tk_test(segmentation_model_file_test
  SOURCES model_file_test.cpp
  DEPS tk_segmentation nlohmann_json::nlohmann_json
  LABELS unit)
if(TK_WITH_TORCH)
  # Gradient checks and a short training run (the network is torch-free at its header).
  tk_test(segmentation_network_test
    SOURCES network_test.cpp
    DEPS tk_segmentation
    LABELS unit)
endif()
