# Domains in dependency order: each may use only those above it (docs/architecture.md).
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(io)
add_subdirectory(rockmass)
add_subdirectory(report)
add_subdirectory(photo)
add_subdirectory(sfm)
add_subdirectory(synth)
