#pragma once
// What a person can follow while a cell operates: a timestamped log file per run in the
// state directory (spdlog) and progress lines with the elapsed time on stderr.
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>

namespace spdlog {
class logger;
}

namespace granular::cli {

/// How progress reaches stderr: `auto` (plain lines; the default), `plain` (one line per
/// step, "[  12.3 s] scoop 1: 73.2 mg in the scoop", also when stderr is a file or pipe),
/// `none` (nothing on stderr; the log file still has every line).
enum class ProgressMode { automatic, plain, none };
/// Throws UsageError for a name other than auto, plain, none.
[[nodiscard]] ProgressMode progress_mode_from_string(const std::string& name);

/// The log of one run: state_directory()/logs/granular-YYYYMMDDTHHMMSSZ-PID-COMMAND.log,
/// opened at construction (the 200 newest run logs are kept, older ones removed), with every line
/// timestamped (UTC, ms). `level` is one of trace, debug, info, warn, error, off (UsageError
/// otherwise). It becomes spdlog's default logger while it lives, so library code may log with
/// spdlog::info() as well.
class RunLog {
 public:
  RunLog(const std::string& command, const std::string& level, ProgressMode progress);
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// A progress line: to the log (info) and, unless the mode is none, to stderr with the
  /// seconds since the run began.
  void progress(const std::string& line);
  void info(const std::string& line);
  void warn(const std::string& line);
  [[nodiscard]] double elapsed_s() const;

 private:
  std::filesystem::path path_;
  ProgressMode mode_;
  std::chrono::steady_clock::time_point start_;
  std::shared_ptr<spdlog::logger> logger_;
  std::shared_ptr<spdlog::logger> previous_;
};

}  // namespace granular::cli
