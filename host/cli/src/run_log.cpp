#include "granular/cli/run_log.hpp"

#include <fmt/format.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ctime>
#include <vector>

#include "granular/cli/control_socket.hpp"
#include "granular/common/errors.hpp"

namespace granular::cli {

ProgressMode progress_mode_from_string(const std::string& name) {
  if (name == "auto") return ProgressMode::automatic;
  if (name == "plain") return ProgressMode::plain;
  if (name == "none") return ProgressMode::none;
  throw UsageError("--progress must be auto, plain or none, not " + name);
}

namespace {
spdlog::level::level_enum level_from_string(const std::string& name) {
  static const std::pair<const char*, spdlog::level::level_enum> kLevels[] = {
      {"trace", spdlog::level::trace}, {"debug", spdlog::level::debug},
      {"info", spdlog::level::info},   {"warn", spdlog::level::warn},
      {"error", spdlog::level::err},   {"off", spdlog::level::off}};
  for (const auto& [n, l] : kLevels)
    if (name == n) return l;
  throw UsageError("--log-level must be trace, debug, info, warn, error or off, not " + name);
}
/// Keeps the newest kKeptLogs - 1 run logs of `dir` (the names sort by their UTC time).
void prune_logs(const std::filesystem::path& dir) {
  constexpr std::size_t kKeptLogs = 200;
  std::vector<std::filesystem::path> logs;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("granular-", 0) == 0 && e.path().extension() == ".log") logs.push_back(e.path());
  }
  if (logs.size() < kKeptLogs) return;
  std::sort(logs.begin(), logs.end());
  for (std::size_t i = 0; i + kKeptLogs - 1 < logs.size(); ++i)
    std::filesystem::remove(logs[i], ec);
}
}  // namespace

RunLog::RunLog(const std::string& command, const std::string& level, ProgressMode progress)
    : mode_(progress), start_(std::chrono::steady_clock::now()) {
  const auto lvl = level_from_string(level);
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof stamp, "%Y%m%dT%H%M%SZ", &utc);
  const auto dir = state_directory() / "logs";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  prune_logs(dir);
  path_ = dir / fmt::format("granular-{}-{}-{}.log", stamp, ::getpid(), command);
  try {
    auto sink = std::make_shared<spdlog::sinks::basic_file_sink_mt>(path_.string(), true);
    logger_ = std::make_shared<spdlog::logger>("granular", sink);
  } catch (const spdlog::spdlog_ex& e) {
    throw UsageError(fmt::format("log file {} cannot be written: {}", path_.string(), e.what()));
  }
  logger_->set_pattern("%Y-%m-%dT%H:%M:%S.%eZ %l %v", spdlog::pattern_time_type::utc);
  logger_->set_level(lvl);
  logger_->flush_on(spdlog::level::trace);  // a run stopped by a signal keeps every line
  previous_ = spdlog::default_logger();
  spdlog::set_default_logger(logger_);
  logger_->info("granular {} (pid {})", command, ::getpid());
}

RunLog::~RunLog() {
  logger_->info("run ended after {:.1f} s", elapsed_s());
  logger_->flush();
  if (previous_) spdlog::set_default_logger(previous_);
}

double RunLog::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void RunLog::progress(const std::string& line) {
  logger_->info("{}", line);
  if (mode_ == ProgressMode::none) return;
  std::fprintf(stderr, "[%7.1f s] %s\n", elapsed_s(), line.c_str());
  std::fflush(stderr);
}

void RunLog::info(const std::string& line) {
  logger_->info("{}", line);
}
void RunLog::warn(const std::string& line) {
  logger_->warn("{}", line);
}

}  // namespace granular::cli
