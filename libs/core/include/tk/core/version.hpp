// The toolkit version and the git commit it was built from.
#pragma once

#include <string>

namespace tk::core {
std::string VersionString();  // "0.1.0"
std::string GitHash();        // short hash, "+dirty" when built from a modified tree, or "unknown"
}  // namespace tk::core
