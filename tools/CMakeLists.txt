# One thin executable per pipeline step.
add_subdirectory(synth)
add_subdirectory(curvature)
add_subdirectory(structplanes)
add_subdirectory(convert)
add_subdirectory(calibrate)
add_subdirectory(enhance)
add_subdirectory(match)
add_subdirectory(sfm)
