# Domains in dependency order: each may use only those above it.
add_subdirectory(core)
add_subdirectory(io)
