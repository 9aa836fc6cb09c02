#pragma once
// Runs tests/gpr/sklearn_reference.py with Debian's /usr/bin/python3 on a JSON request.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace granular::gpr::testing {

inline nlohmann::json run_sklearn(const nlohmann::json& request, const std::string& tag) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("gpr_sklearn_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto in = dir / "request.json", out = dir / "answer.json";
  std::ofstream(in) << request.dump();
  const std::string cmd = "/usr/bin/python3 " GRANULAR_SOURCE_DIR
                          "/tests/gpr/sklearn_reference.py " +
                          in.string() + " " + out.string();
  const int rc = std::system(cmd.c_str());
  EXPECT_EQ(rc, 0) << cmd;
  nlohmann::json answer = nlohmann::json::parse(std::ifstream(out));
  std::filesystem::remove_all(dir);
  return answer;
}

}  // namespace granular::gpr::testing
