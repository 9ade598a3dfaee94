// LZF decompression (the format of liblzf, used by PCD binary_compressed). Private to tk_io.
#pragma once

#include <cstddef>
#include <string>

namespace tk::io::detail {

// Decompresses `in` into exactly `out_size` bytes at `out`. Returns an empty string on success,
// else what is wrong (a back reference before the start, output overrun, truncated input, or
// fewer bytes than expected).
std::string LzfDecompress(const unsigned char* in, std::size_t in_size, unsigned char* out,
                          std::size_t out_size);

}  // namespace tk::io::detail
