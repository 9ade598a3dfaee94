tk_test(rockmass_test
  SOURCES test_meshes.cpp curvature_test.cpp flatness_test.cpp
          sphere_clustering_test.cpp discontinuity_sets_test.cpp synth_face_sets_test.cpp
          structplanes_run_test.cpp cloud_normals_test.cpp
  DEPS tk_rockmass tk_synth
  LABELS unit)
tk_heavy_tests(rockmass_test SynthFaceSets.ExactMeshTriangles SynthFaceSets.ExactMeshTrianglesShares)
tk_test(traces_test
  SOURCES test_meshes.cpp traces_test.cpp
  DEPS tk_rockmass
  LABELS unit)
