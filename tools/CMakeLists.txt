# One thin executable per pipeline step.
add_subdirectory(synth)
add_subdirectory(curvature)
add_subdirectory(structplanes)
add_subdirectory(convert)
