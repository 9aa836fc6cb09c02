// The control socket of a running granular (`granular stop`): stop and status requests,
// bad requests answered with an error, one owner per cell; and the run's log file.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "common/scratch.hpp"
#include "granular/cli/control_socket.hpp"
#include "granular/cli/run_log.hpp"
#include "granular/common/errors.hpp"
#include "granular/common/stop.hpp"

namespace gc = granular::cli;

namespace {
class ControlSocketTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = granular::testing::scratch_file("state");
    std::filesystem::create_directories(dir_);
    ::setenv("GRANULAR_STATE_DIR", dir_.c_str(), 1);
    granular::clear_stop();
  }
  void TearDown() override {
    ::unsetenv("GRANULAR_STATE_DIR");
    granular::clear_stop();
  }
  std::filesystem::path dir_;
};
}  // namespace

TEST_F(ControlSocketTest, StopRequestsAStopAndStatusNamesTheOperation) {
  const auto path = gc::control_socket_path("lab irb120/1");
  EXPECT_EQ(path.filename(), "lab_irb120_1.sock");
  EXPECT_EQ(path.parent_path(), dir_ / "run");
  gc::ControlSocket socket(path, "dispense");
  const std::string status = gc::control_request(path, "status");
  EXPECT_EQ(status.rfind("ok running dispense pid ", 0), 0u) << status;
  EXPECT_EQ(granular::stop_requested(), granular::StopReason::none);
  const std::string stop = gc::control_request(path, "stop");
  EXPECT_EQ(stop.rfind("ok stopping dispense", 0), 0u) << stop;
  EXPECT_EQ(granular::stop_requested(), granular::StopReason::control_socket);
  EXPECT_EQ(socket.requests(), 2);
}

TEST_F(ControlSocketTest, ABadRequestIsAnsweredWithAnErrorAndChangesNothing) {
  const auto path = gc::control_socket_path("cell");
  gc::ControlSocket socket(path, "train");
  const std::string answer = gc::control_request(path, "halt now");
  EXPECT_EQ(answer.rfind("error unknown request \"halt now\"", 0), 0u) << answer;
  const std::string long_answer = gc::control_request(path, std::string(400, 'x'));
  EXPECT_EQ(long_answer.rfind("error the request must be one line", 0), 0u) << long_answer;
  EXPECT_EQ(granular::stop_requested(), granular::StopReason::none);
}

TEST_F(ControlSocketTest, OneOwnerPerCellAndNothingToStopWhenNoneRuns) {
  const auto path = gc::control_socket_path("cell");
  EXPECT_THROW((void)gc::control_request(path, "stop"), granular::CellFault);
  {
    gc::ControlSocket owner(path, "dispense");
    try {
      gc::ControlSocket second(path, "train");
      FAIL() << "a second owner was allowed";
    } catch (const granular::UsageError& e) {
      EXPECT_NE(std::string(e.what()).find("in use by another granular"), std::string::npos)
          << e.what();
    }
  }
  EXPECT_FALSE(std::filesystem::exists(path)) << "the socket file was left behind";
  gc::ControlSocket again(path, "dispense");  // free again
}

TEST_F(ControlSocketTest, ARunLogIsATimestampedFileInTheStateDirectory) {
  std::filesystem::path path;
  {
    gc::RunLog log("dispense", "info", gc::ProgressMode::none);
    path = log.path();
    log.progress("scoop 1: 73.2 mg in the scoop");
    log.info("detail");
  }
  EXPECT_EQ(path.parent_path(), dir_ / "logs");
  EXPECT_NE(path.filename().string().find("-dispense.log"), std::string::npos) << path;
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  EXPECT_NE(text.find("Z info scoop 1: 73.2 mg in the scoop"), std::string::npos) << text;
  EXPECT_NE(text.find("run ended after"), std::string::npos) << text;
  {
    gc::RunLog quiet("train", "warn", gc::ProgressMode::none);
    quiet.info("not written");
    quiet.warn("written");
    std::ifstream q(quiet.path());
    std::stringstream qs;
    qs << q.rdbuf();
    EXPECT_EQ(qs.str().find("not written"), std::string::npos) << qs.str();
    EXPECT_NE(qs.str().find("warning written"), std::string::npos) << qs.str();
  }
  EXPECT_THROW(gc::RunLog("x", "chatty", gc::ProgressMode::none), granular::UsageError);
  EXPECT_THROW((void)gc::progress_mode_from_string("loud"), granular::UsageError);
}
