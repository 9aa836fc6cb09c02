#include "granular/common/data_directory.hpp"

#include <cstdlib>
#include <string>
#include <system_error>

#include "granular/common/errors.hpp"

namespace granular {

namespace {

constexpr int kMaxLevelsUp = 6;

}  // namespace

std::filesystem::path data_directory() {
  if (const char* env = std::getenv("GRANULAR_DATA_DIR"); env != nullptr && *env != '\0') {
    std::filesystem::path dir(env);
    if (!std::filesystem::is_directory(dir)) {
      throw UsageError("GRANULAR_DATA_DIR=" + dir.string() + " is not a directory");
    }
    return dir;
  }
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw UsageError("cannot find the data directory: /proc/self/exe: " + ec.message());
  std::filesystem::path dir = exe.parent_path();
  for (int level = 0; level <= kMaxLevelsUp && !dir.empty(); ++level) {
    std::filesystem::path candidate = dir / "share" / "granular";
    if (std::filesystem::is_directory(candidate, ec)) return candidate;
    if (dir == dir.root_path()) break;
    dir = dir.parent_path();
  }
  throw UsageError("cannot find the data directory share/granular above " +
                   exe.parent_path().string() + " (set GRANULAR_DATA_DIR)");
}

}  // namespace granular
