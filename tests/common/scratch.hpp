#pragma once
// A directory for one test process's files (stores, cell files, images) under the system's
// temporary directory, removed with everything in it when the process exits normally. CTest
// runs each test case as its own process, so cases do not share files.
#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace granular::testing {

inline const std::filesystem::path& scratch_dir() {
  struct Dir {
    std::filesystem::path path;
    Dir()
        : path(std::filesystem::temp_directory_path() /
               ("granular-test-" + std::to_string(::getpid()))) {
      std::filesystem::remove_all(path);
      std::filesystem::create_directories(path);
    }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  return dir.path;
}

/// scratch_dir() / name, with no file of that name (nor SQLite's -wal and -shm) left there.
inline std::filesystem::path scratch_file(const std::string& name) {
  const std::filesystem::path p = scratch_dir() / name;
  std::error_code ec;
  std::filesystem::remove_all(p, ec);
  std::filesystem::remove(p.string() + "-wal", ec);
  std::filesystem::remove(p.string() + "-shm", ec);
  return p;
}

}  // namespace granular::testing
