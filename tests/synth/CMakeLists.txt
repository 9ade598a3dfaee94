tk_test(synth_face_test
  SOURCES face_scene_test.cpp
  DEPS tk_synth
  LABELS unit)
