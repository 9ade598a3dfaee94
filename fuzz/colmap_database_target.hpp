// The COLMAP database fuzz target (see colmap_database_target.cpp).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>

namespace tk::fuzz {

// Builds a database at `path` from the rows the bytes describe and reads it back with every
// reader of tk::io::ColmapDatabase.
void RunColmapDatabaseTarget(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size);

}  // namespace tk::fuzz
