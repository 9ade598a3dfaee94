add_subdirectory(support)
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(io)
