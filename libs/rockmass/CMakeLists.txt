tk_library(rockmass
  SOURCES
    src/cloud_elements.cpp
    src/local_plane.cpp
    src/curvature.cpp
    src/curvature_run.cpp
    src/discontinuity_sets.cpp
    src/flatness.cpp
    src/mesh_measures.cpp
    src/mesh_selection.cpp
    src/planar_patches.cpp
    src/sphere_clustering.cpp
    src/structplanes_run.cpp
    src/trace_graph.cpp
    src/trace_skeleton.cpp
    src/traces.cpp
    src/traces_output.cpp
    src/triangle_normals.cpp
    src/triangle_relief.cpp
  PUBLIC_DEPS tk_io tk_geometry
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
