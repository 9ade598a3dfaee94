# One thin executable per pipeline step.
add_subdirectory(synth)
