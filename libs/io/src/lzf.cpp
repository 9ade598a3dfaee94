// LZF stream: a control byte c; c < 32: a literal run of c + 1 bytes follows; else a back
// reference of length (c >> 5) + 2 (when c >> 5 == 7, the next byte is added to the length) at
// distance ((c & 31) << 8) + next byte + 1 behind the output position.
#include "lzf.hpp"

#include <cstring>

namespace tk::io::detail {

std::string LzfDecompress(const unsigned char* in, std::size_t in_size, unsigned char* out,
                          std::size_t out_size) {
  std::size_t ip = 0, op = 0;
  while (ip < in_size) {
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t len = ctrl + 1;
      if (ip + len > in_size) return "truncated literal run";
      if (op + len > out_size) return "output longer than declared";
      std::memcpy(out + op, in + ip, len);
      ip += len;
      op += len;
      continue;
    }
    std::size_t len = ctrl >> 5;
    if (len == 7) {
      if (ip >= in_size) return "truncated back reference";
      len += in[ip++];
    }
    len += 2;
    if (ip >= in_size) return "truncated back reference";
    const std::size_t distance = ((ctrl & 31u) << 8) + in[ip++] + 1;
    if (distance > op) return "back reference before the start of the data";
    if (op + len > out_size) return "output longer than declared";
    // Overlapping copies repeat the pattern: byte by byte.
    for (std::size_t k = 0; k < len; ++k, ++op) out[op] = out[op - distance];
  }
  if (op != out_size) {
    return "decompressed to " + std::to_string(op) + " bytes, expected " + std::to_string(out_size);
  }
  return {};
}

}  // namespace tk::io::detail
