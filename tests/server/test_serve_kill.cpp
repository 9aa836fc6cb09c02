// kill -9 of a real `granular serve` process with one job running and five queued: after a
// restart the running one is `interrupted` (with its record) and never run again, the five
// run, and nothing is lost or run twice.
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include "common/scratch.hpp"
#include "granular/store/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

struct ServeProcess {
  pid_t pid = -1;
  std::FILE* out = nullptr;
  std::string first_lines;

  ServeProcess(const fs::path& store, const fs::path& token, int port) {
    int fds[2];
    EXPECT_EQ(::pipe(fds), 0);
    pid = ::fork();
    if (pid == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::close(fds[0]);
      const std::string bin = std::string(GRANULAR_BINARY_DIR) + "/bin/granular";
      const std::string listen = "127.0.0.1:" + std::to_string(port);
      ::execl(bin.c_str(), bin.c_str(), "serve", "--store", store.c_str(), "--token-file",
              token.c_str(), "--listen", listen.c_str(), "--container", "3000",
              static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::close(fds[1]);
    out = ::fdopen(fds[0], "r");
    // Up once it printed its address and the token's file (two lines, more after a crash).
    char line[1024];
    for (int i = 0; i < 2 && std::fgets(line, sizeof line, out); ++i) first_lines += line;
  }
  void kill9() {
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status));
    pid = -1;
  }
  std::string more_line() {
    char line[1024];
    return std::fgets(line, sizeof line, out) ? line : "";
  }
  ~ServeProcess() {
    if (pid > 0) {
      ::kill(pid, SIGTERM);
      ::waitpid(pid, nullptr, 0);
    }
    if (out) std::fclose(out);
  }
};

}  // namespace

TEST(ServeKill, KillNineWithOneRunningAndFiveQueuedLosesNothingAndRunsNothingTwice) {
  const fs::path store = granular::testing::scratch_file("kill.sqlite");
  const fs::path token_file = granular::testing::scratch_dir() / "kill-state" / "token";
  const int port = 20000 + static_cast<int>(::getpid() % 20000);
  std::string token;
  {
    ServeProcess serve(store, token_file, port);
    ASSERT_NE(serve.first_lines.find("token"), std::string::npos) << serve.first_lines;
    std::ifstream(token_file) >> token;
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(10, 0);
    const httplib::Headers auth = {{"Authorization", "Bearer " + token}};
    for (int i = 0; i < 6; ++i) {
      const json body = {{"sample_id", "K" + std::to_string(i)},
                         {"target_mg", 20.0 + i},
                         {"strategy", "baseline"}};
      auto res = c.Post("/api/v1/jobs", auth, body.dump(), "application/json");
      ASSERT_TRUE(res);
      ASSERT_EQ(res->status, 201) << res->body;
    }
    // Kill it while the first job runs (well inside it: its phase has begun).
    bool running = false;
    for (int i = 0; i < 1200 && !running; ++i) {
      const json s = json::parse(c.Get("/api/v1/status")->body);
      running = !s["current_job"].is_null() && s["current_job"]["id"] == 1 && !s["phase"].is_null();
      if (!running) std::this_thread::sleep_for(50ms);
    }
    ASSERT_TRUE(running);
    serve.kill9();
  }
  {
    ServeProcess serve(store, token_file, port);
    EXPECT_NE(serve.more_line().find("1 job(s) were running"), std::string::npos);
    httplib::Client c("127.0.0.1", port);
    c.set_read_timeout(10, 0);
    bool all_final = false;
    for (int i = 0; i < 6000 && !all_final; ++i) {  // at most 10 minutes on a loaded machine
      const json jobs = json::parse(c.Get("/api/v1/jobs")->body);
      all_final = jobs.size() == 6;
      for (const json& j : jobs)
        all_final = all_final && j["state"] != "queued" && j["state"] != "running";
      if (!all_final) std::this_thread::sleep_for(100ms);
    }
    ASSERT_TRUE(all_final);
    const json jobs = json::parse(c.Get("/api/v1/jobs")->body);
    EXPECT_EQ(jobs[0]["state"], "interrupted");
    for (std::size_t i = 1; i < 6; ++i) {
      const std::string state = jobs[i]["state"];
      EXPECT_TRUE(state == "done" || state == "failed") << jobs[i].dump();
      EXPECT_FALSE(jobs[i]["dispense_id"].is_null()) << jobs[i].dump();
    }
  }
  granular::store::TrialStore st(store);
  const auto records = st.dosing_records();
  ASSERT_EQ(records.size(), 6u);  // one per job: none lost, none twice
  for (std::size_t i = 0; i < records.size(); ++i)
    EXPECT_EQ(records[i].sample_id, "K" + std::to_string(i));
  EXPECT_EQ(records[0].outcome, "interrupted");
  EXPECT_TRUE(st.verify_records().ok());
  // Six dispenses: the interrupted one (recovered by the supervisor before the next) and the
  // five; the interrupted job was not dispensed again.
  const auto dispenses = st.dispenses();
  EXPECT_EQ(dispenses.size(), 6u);
  EXPECT_EQ(dispenses[0].state, granular::store::DispenseState::recovered);
}
