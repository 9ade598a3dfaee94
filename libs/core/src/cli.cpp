#include "tk/core/cli.hpp"

#include <csignal>
#include <cstdio>
#include <iostream>
#include <new>
#include <nlohmann/json.hpp>

#include "json_config.hpp"
#include "tk/core/error.hpp"
#include "tk/core/log.hpp"
#include "tk/core/parallel.hpp"
#include "tk/core/version.hpp"

namespace tk::core {
namespace {

nlohmann::json TypedValue(const std::string& text) {
  if (text == "true") return true;
  if (text == "false") return false;
  if (!text.empty()) {
    char* end = nullptr;
    const long long as_int = std::strtoll(text.c_str(), &end, 10);
    if (*end == '\0') return as_int;
    const double as_double = std::strtod(text.c_str(), &end);
    if (*end == '\0') return as_double;
  }
  return text;
}

// An option's default as the report records it: a list for an option of several values (CLI11
// writes their default as "[a,b]").
nlohmann::json DefaultValue(const std::string& text, bool several) {
  if (!several || text.size() < 2 || text.front() != '[' || text.back() != ']') return TypedValue(text);
  nlohmann::json list = nlohmann::json::array();
  std::size_t begin = 1;
  while (begin < text.size() - 1) {
    std::size_t end = text.find(',', begin);
    if (end == std::string::npos) end = text.size() - 1;
    list.push_back(TypedValue(text.substr(begin, end - begin)));
    begin = end + 1;
  }
  return list;
}

void CollectOptions(const CLI::App& app, nlohmann::json& out) {
  for (const CLI::Option* opt : app.get_options()) {
    std::string name = opt->get_single_name();
    if (name.empty() || name == "help" || name == "version" || name == "config") continue;
    if (opt->get_type_size() == 0) {  // a flag
      out[name] = opt->count() > 0;
      continue;
    }
    if (opt->count() > 0) {
      const auto& results = opt->results();
      if (results.size() == 1 && opt->get_items_expected_max() <= 1) {
        out[name] = TypedValue(results[0]);
      } else {
        nlohmann::json list = nlohmann::json::array();
        for (const auto& r : results) list.push_back(TypedValue(r));
        out[name] = std::move(list);
      }
    } else if (!opt->get_default_str().empty()) {
      out[name] = DefaultValue(opt->get_default_str(), opt->get_items_expected_max() > 1);
    } else {
      out[name] = nullptr;
    }
  }
  for (const CLI::App* sub : app.get_subcommands()) {
    nlohmann::json sub_options = nlohmann::json::object();
    CollectOptions(*sub, sub_options);
    out[sub->get_name()] = std::move(sub_options);
  }
}

}  // namespace

ToolApp::ToolApp(std::string name, std::string description)
    : name_(std::move(name)), app_(std::make_unique<CLI::App>(std::move(description), name_)) {
  app_->set_version_flag("--version", name_ + " (tunnelkit) " + VersionString() + " git " +
                                          GitHash());
  app_->option_defaults()->always_capture_default();
  app_->fallthrough();
  app_->config_formatter(std::make_shared<JsonConfig>());
  app_->set_config("--config", "", "Read options from a JSON file (keys = long option names); "
                                   "options on the command line win");
  app_->add_option("--threads", common_.threads, "Worker threads (0 = all cores)")
      ->check(CLI::NonNegativeNumber);
  app_->add_option("--seed", common_.seed, "Seed of every random step (same seed, same output)");
  app_->add_option("--report", common_.report_path, "Write the JSON run report to this file");
  app_->add_flag("-q,--quiet", common_.quiet, "No progress or info lines on stderr");
  app_->footer("Exit status: 0 success, 1 data or runtime error, 2 usage error.\n"
               "Documentation: docs/" + name_ + ".md");
  progress_ = MakeStderrProgress(name_, true);
  report_ = std::make_unique<RunReport>(name_);
}

ToolApp::~ToolApp() = default;

bool ToolApp::Parse(int argc, char** argv) {
  try {
    app_->parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app_->help();
    return false;
  } catch (const CLI::CallForAllHelp&) {
    std::cout << app_->help("", CLI::AppFormatMode::All);
    return false;
  } catch (const CLI::CallForVersion&) {
    std::cout << app_->version() << '\n';
    return false;
  } catch (const CLI::FileError& e) {
    throw Error(std::string("--config: ") + e.what());
  } catch (const CLI::ParseError& e) {
    throw UsageError(std::string(e.what()) + " (see '" + name_ + " --help')");
  }
  SetThreadCount(common_.threads);
  SetLogTool(name_, common_.quiet);
  progress_ = MakeStderrProgress(name_, common_.quiet);
  report_->SetCommandLine(argc, argv);
  report_->SetParameters(nlohmann::json::parse(OptionsAsJsonText(*app_)));
  report_->SetSeed(common_.seed);
  report_->SetThreads(ThreadCount());
  return true;
}

void ToolApp::FinishReport() {
  if (!common_.report_path.empty()) report_->Write(common_.report_path);
}

std::string OptionsAsJsonText(const CLI::App& app) {
  nlohmann::json out = nlohmann::json::object();
  CollectOptions(app, out);
  return out.dump();
}

int RunTool(const std::string& tool, const std::function<int()>& body) {
  // A write past the file-size limit (ulimit -f) then fails like a full disk -- the output's
  // stream reports it, the tool exits 1 naming the file, and no partial output stays -- instead
  // of the default SIGXFSZ killing the process with its temporary file left behind.
  std::signal(SIGXFSZ, SIG_IGN);
  try {
    return body();
  } catch (const tk::Error& e) {
    std::fprintf(stderr, "%s: error: %s\n", tool.c_str(), e.what());
    return static_cast<int>(e.code());
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "%s: error: out of memory\n", tool.c_str());
    return static_cast<int>(ExitCode::kDataError);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: internal error: %s\n", tool.c_str(), e.what());
    return static_cast<int>(ExitCode::kDataError);
  }
}

}  // namespace tk::core
