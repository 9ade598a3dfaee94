// CLI11 config formatter for --config FILE.json (keys = long option names).
#pragma once

#include <CLI/CLI.hpp>

namespace tk::core {

class JsonConfig : public CLI::Config {
 public:
  std::string to_config(const CLI::App* app, bool default_also, bool write_description,
                        std::string prefix) const override;
  std::vector<CLI::ConfigItem> from_config(std::istream& input) const override;
};

}  // namespace tk::core
