#include "tk/core/run_report.hpp"

#include <nlohmann/json.hpp>
#include <system_error>

#include "tk/core/atomic_file.hpp"
#include "tk/core/version.hpp"

namespace tk::core {

RunReport::RunReport(const std::string& tool) : doc_(std::make_unique<nlohmann::json>()) {
  auto& d = *doc_;
  d["schema_version"] = kReportSchemaVersion;
  d["tool"] = tool;
  d["version"] = VersionString();
  d["git"] = GitHash();
  d["inputs"] = nlohmann::json::array();
  d["outputs"] = nlohmann::json::array();
  d["stages"] = nlohmann::json::array();
  d["warnings"] = nlohmann::json::array();
  d["parameters"] = nlohmann::json::object();
  d["results"] = nlohmann::json::object();
}

RunReport::~RunReport() = default;

void RunReport::SetCommandLine(int argc, char** argv) {
  auto args = nlohmann::json::array();
  for (int i = 0; i < argc; ++i) args.push_back(argv[i]);
  (*doc_)["command_line"] = std::move(args);
}

void RunReport::SetParameters(const nlohmann::json& parameters) {
  (*doc_)["parameters"] = parameters;
}
void RunReport::SetSeed(std::uint64_t seed) { (*doc_)["seed"] = seed; }
void RunReport::SetThreads(int threads) { (*doc_)["threads"] = threads; }

void RunReport::AddInput(const std::filesystem::path& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  nlohmann::json entry = {{"path", path.string()}};
  if (!ec) entry["bytes"] = size;
  (*doc_)["inputs"].push_back(std::move(entry));
}

void RunReport::AddOutput(const std::filesystem::path& path) {
  (*doc_)["outputs"].push_back(path.string());
}

void RunReport::AddWarning(const std::string& warning) { (*doc_)["warnings"].push_back(warning); }

void RunReport::AddStage(const std::string& name, double seconds, const nlohmann::json& counts) {
  nlohmann::json stage = {{"name", name}, {"seconds", seconds}};
  if (counts.is_object()) stage.update(counts);
  (*doc_)["stages"].push_back(std::move(stage));
}

void RunReport::AddStage(const std::string& name, double seconds) {
  AddStage(name, seconds, nlohmann::json::object());
}

nlohmann::json& RunReport::results() { return (*doc_)["results"]; }
const nlohmann::json& RunReport::document() const { return *doc_; }

void RunReport::Write(const std::filesystem::path& path) const {
  WriteFileAtomically(path, [&](std::ostream& out) { out << doc_->dump(2) << '\n'; });
}

StageTimer::StageTimer(RunReport& report, std::string name)
    : report_(report), name_(std::move(name)), start_(std::chrono::steady_clock::now()) {}

StageTimer::~StageTimer() {
  if (!stopped_) Stop();
}

double StageTimer::Stop() {
  const double s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (!stopped_) report_.AddStage(name_, s);
  stopped_ = true;
  return s;
}

}  // namespace tk::core
