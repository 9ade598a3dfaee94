# Tunnel point-cloud segmentation ([tunnel-pointnet] §2.2): PointNet++ in libtorch (one TU),
# sampling and ball query in plain C++, blocks along the chainage, metrics, a geometric baseline.
set(tk_segmentation_network src/network_none.cpp)
set(tk_segmentation_torch "")
if(TK_WITH_TORCH)
  set(tk_segmentation_network src/network_torch.cpp)
  set(tk_segmentation_torch ${TORCH_LIBRARIES})
endif()
tk_library(segmentation
  SOURCES
    src/allocator.cpp
    src/blocks.cpp
    src/classes.cpp
    src/geometric.cpp
    src/metrics.cpp
    src/model_file.cpp
    src/network_options.cpp
    src/sampling.cpp
    src/segment_run.cpp
    ${tk_segmentation_network}
  PUBLIC_DEPS tk_core tk_io tk_tunnel Eigen3::Eigen
  PRIVATE_DEPS nlohmann_json::nlohmann_json ${tk_segmentation_torch})
if(TK_WITH_TORCH)
  # Torch's own headers trip -Wpedantic/-Wextra; they are system headers here.
  target_include_directories(tk_segmentation SYSTEM PRIVATE ${TORCH_INCLUDE_DIRS})
  target_compile_options(tk_segmentation PRIVATE ${TORCH_CXX_FLAGS})
  target_compile_definitions(tk_segmentation PUBLIC TK_HAVE_TORCH=1)
endif()
