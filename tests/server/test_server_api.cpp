// The dosing server's HTTP API with a plain HTTP client (cpp-httplib's Client), on the
// supervisor's stand-in cell (tests/common/fake_cell.hpp): every documented route answers,
// every error code (400 naming the field, 401, 404, 409, 413), jobs run one at a time to a
// verified record, the events stream, and a stop aborts the running job.
#include <gtest/gtest.h>
#include <httplib.h>
#include <sys/stat.h>
#include <nlohmann/json.hpp>

#include <condition_variable>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include "common/fake_cell.hpp"
#include "common/scratch.hpp"
#include "granular/server/server.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace fs = std::filesystem;
namespace gsv = granular::supervisor;
using nlohmann::json;
using namespace std::chrono_literals;

namespace {

/// A gate the test opens: the fake robot's scoops wait at it while it is shut.
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  bool open = true;
  bool waiting = false;
  void pass() {
    std::unique_lock lock(m);
    waiting = true;
    cv.notify_all();
    cv.wait(lock, [&] { return open; });
    waiting = false;
  }
  void set(bool o) {
    std::lock_guard lock(m);
    open = o;
    cv.notify_all();
  }
  bool wait_until_waiting() {
    std::unique_lock lock(m);
    return cv.wait_for(lock, 20s, [&] { return waiting; });
  }
};

/// The bytes the stand-in perception hands over as its n-th frame (a PNG signature, then n:
/// the server passes them on as they are, without decoding).
std::vector<std::uint8_t> frame_bytes(int n) {
  std::vector<std::uint8_t> b = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (char c : std::to_string(n)) b.push_back(static_cast<std::uint8_t>(c));
  return b;
}

class GatedCell : public fake::FakeCell {
 public:
  GatedCell(granular::VirtualClock& c, Gate& g) : FakeCell(c, 2500.0, 3.0, 7), gate_(g) {}
  void scoop(const gsv::ScoopPath& p, gsv::ScoopDive d) override {
    gate_.pass();
    FakeCell::scoop(p, d);
  }
  void set_frame_sink(const gsv::FrameSink& sink) override { sink_ = sink; }
  gsv::SceneAssessment assess(double mass_mg) override {
    gsv::SceneAssessment s = FakeCell::assess(mass_mg);
    if (sink_) {
      ++frames_;
      sink_({frame_bytes(frames_), 4, 3, s.score, s.covered_fraction});
    }
    return s;
  }

 private:
  Gate& gate_;
  gsv::FrameSink sink_;
  int frames_ = 0;
};

class FakeSession final : public gsv::CellSession {
 public:
  FakeSession(const gsv::CellConfig& c, Gate& gate) : config_(c), cell_(clock_, gate) {}
  granular::Clock& clock() override { return clock_; }
  const gsv::CellConfig& config() const override { return config_; }
  gsv::CellPorts ports() override { return cell_.ports(); }
  gsv::TruthProbe* referee() override { return &cell_; }
  std::vector<std::pair<std::string, std::string>> status() override {
    return {{"connection", "fake cell"}};
  }
  gsv::CellSnapshot snapshot() override {
    return {cell_.in_source_mg(), std::array<double, 6>{1, 2, 3, 4, 5, 6}};
  }
  gsv::BalanceInfo balance_info() override { return {"fake balance SN 42", "2026-03-04"}; }

 private:
  gsv::CellConfig config_;
  granular::VirtualClock clock_;
  GatedCell cell_;
};

struct Running {
  Gate gate;
  fs::path store;
  fs::path token_file;
  std::unique_ptr<granular::server::DosingServer> server;
  std::string token;
  std::unique_ptr<httplib::Client> client;

  explicit Running(const std::string& name) {
    store = granular::testing::scratch_file(name + ".sqlite");
    token_file = granular::testing::scratch_dir() / (name + "-state") / "token";
    fs::remove_all(token_file.parent_path());
    granular::server::ServeOptions o;
    o.store_file = store;
    o.token_file = token_file;
    o.listen = "127.0.0.1:0";
    o.software_version = "9.9.9-test";
    gsv::CellBackends b;
    b.open_simulated = [this](const gsv::CellConfig& c, const gsv::SimulatedCellOptions&) {
      return std::make_unique<FakeSession>(c, gate);
    };
    server = std::make_unique<granular::server::DosingServer>(o, b);
    server->start();
    std::ifstream in(token_file);
    std::getline(in, token);
    client = std::make_unique<httplib::Client>("127.0.0.1", server->port());
    client->set_read_timeout(10, 0);
  }
  ~Running() { server->stop(); }

  httplib::Headers auth() const { return {{"Authorization", "Bearer " + token}}; }
  httplib::Result post_job(const json& body) {
    return client->Post("/api/v1/jobs", auth(), body.dump(), "application/json");
  }
  json job(std::int64_t id) { return json::parse(client->Get(fmt("/api/v1/jobs/", id))->body); }
  static std::string fmt(const std::string& a, std::int64_t id) { return a + std::to_string(id); }
  /// Polls the job until it is in a final state (the fake cell runs a dose in well under 1 s).
  json wait_final(std::int64_t id) {
    for (int i = 0; i < 600; ++i) {
      const json j = job(id);
      const std::string s = j["state"];
      if (s != "queued" && s != "running") return j;
      std::this_thread::sleep_for(50ms);
    }
    return job(id);
  }
};

json valid_job(const std::string& sample = "VIAL-1") {
  return {{"sample_id", sample},
          {"target_mg", 50.0},
          {"strategy", "baseline"},
          {"operator", "ada"},
          {"lot", "L1"}};
}

}  // namespace

TEST(ServerApi, TokenFileIsCreatedPrivateAndWritesNeedIt) {
  Running r("auth");
  struct stat st {};
  ASSERT_EQ(::stat(r.token_file.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_GE(r.token.size(), 32u);
  auto no_token = r.client->Post("/api/v1/jobs", valid_job().dump(), "application/json");
  ASSERT_TRUE(no_token);
  EXPECT_EQ(no_token->status, 401);
  EXPECT_EQ(json::parse(no_token->body)["field"], "Authorization");
  auto wrong = r.client->Post("/api/v1/jobs", {{"Authorization", "Bearer " + std::string(64, 'a')}},
                              valid_job().dump(), "application/json");
  EXPECT_EQ(wrong->status, 401);
  EXPECT_EQ(r.client->Delete("/api/v1/jobs/1")->status, 401);
  EXPECT_EQ(r.client->Post("/api/v1/stop")->status, 401);
  EXPECT_EQ(r.client->Get("/api/v1/status")->status, 200);                // reads need none
  EXPECT_TRUE(json::parse(r.client->Get("/api/v1/jobs")->body).empty());  // nothing queued
}

TEST(ServerApi, ATokenFileOthersMayReadIsRefused) {
  const fs::path t = granular::testing::scratch_file("open-token");
  { std::ofstream(t) << std::string(40, 'b') << "\n"; }
  ::chmod(t.c_str(), 0644);
  EXPECT_THROW((void)granular::server::load_or_create_token(t), granular::UsageError);
  ::chmod(t.c_str(), 0600);
  EXPECT_EQ(granular::server::load_or_create_token(t), std::string(40, 'b'));
}

TEST(ServerApi, BodiesOver64KiBAre413) {
  Running r("big");
  json body = valid_job();
  body["lot"] = std::string(70 * 1024, 'x');
  auto res = r.post_job(body);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 413);
  EXPECT_TRUE(json::parse(r.client->Get("/api/v1/jobs")->body).empty());
}

TEST(ServerApi, EveryFieldIsValidatedWithA400NamingIt) {
  Running r("fields");
  struct Case {
    json body;
    std::string field;
  };
  auto with = [](const std::string& k, json v) {
    json b = valid_job();
    b[k] = std::move(v);
    return b;
  };
  json missing_sample = valid_job();
  missing_sample.erase("sample_id");
  json missing_target = valid_job();
  missing_target.erase("target_mg");
  const std::vector<Case> cases = {
      {missing_sample, "sample_id"},
      {with("sample_id", ""), "sample_id"},
      {with("sample_id", std::string(65, 'a')), "sample_id"},
      {with("sample_id", "vial 1"), "sample_id"},
      {with("sample_id", "../store"), "sample_id"},
      {with("sample_id", 12), "sample_id"},
      {missing_target, "target_mg"},
      {with("target_mg", 4.0), "target_mg"},
      {with("target_mg", 500.0), "target_mg"},
      {with("target_mg", "50"), "target_mg"},
      {with("tolerance_mg", 0.0), "tolerance_mg"},
      {with("tolerance_mg", 50.0), "tolerance_mg"},
      {with("tolerance_mg", 0.1), "tolerance_mg"},  // under the 0.2 mg every request has
      {with("tolerance_mg", 5.5), "tolerance_mg"},
      {with("target_position", 1), "target_position"},  // the default cell has one target
      {with("target_position", -1), "target_position"},
      {with("target_position", 0.5), "target_position"},
      {with("operator", std::string(200, 'o')), "operator"},
      {with("operator", "a\nb"), "operator"},
      {with("lot", 7), "lot"},
      {with("strategy", "fastest"), "strategy"},
      {with("store", "/etc/passwd"), "store"},  // unknown fields are refused
      {with("cell_file", "x.yaml"), "cell_file"},
  };
  for (const Case& c : cases) {
    auto res = r.post_job(c.body);
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 400) << c.body.dump();
    EXPECT_EQ(json::parse(res->body)["field"], c.field) << c.body.dump() << " " << res->body;
  }
  auto not_json = r.client->Post("/api/v1/jobs", r.auth(), "{oops", "application/json");
  EXPECT_EQ(not_json->status, 400);
  EXPECT_EQ(json::parse(not_json->body)["field"], "body");
  auto array = r.client->Post("/api/v1/jobs", r.auth(), "[1]", "application/json");
  EXPECT_EQ(json::parse(array->body)["field"], "body");
  EXPECT_EQ(r.client->Get("/api/v1/records?since=yesterday")->status, 400);
  EXPECT_EQ(json::parse(r.client->Get("/api/v1/records?since=yesterday")->body)["field"], "since");
  EXPECT_EQ(json::parse(r.client->Get("/api/v1/records?path=/etc")->body)["field"], "path");
  EXPECT_EQ(r.client->Get("/api/v1/jobs?state=sleeping")->status, 400);
  EXPECT_TRUE(json::parse(r.client->Get("/api/v1/jobs")->body).empty());  // none was queued
}

TEST(ServerApi, JobsRunOneAtATimeToVerifiedRecords) {
  Running r("run");
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 3; ++i) {
    auto res = r.post_job(valid_job("V" + std::to_string(i)));
    ASSERT_EQ(res->status, 201) << res->body;
    const json j = json::parse(res->body);
    EXPECT_EQ(j["state"], "queued");
    EXPECT_EQ(res->get_header_value("Location"), "/api/v1/jobs/" + std::to_string(int(j["id"])));
    ids.push_back(j["id"]);
  }
  for (auto id : ids) {
    const json j = r.wait_final(id);
    EXPECT_EQ(j["state"], "done") << j.dump();
    EXPECT_TRUE(j["within_tolerance"].get<bool>());
    EXPECT_NEAR(j["dispensed_mg"].get<double>(), 50.0, 1.0);
    EXPECT_GT(j["cell_duration_s"].get<double>(), 0.0);
  }
  // One at a time: each started after the one before ended (on the store's clock).
  const json records = json::parse(r.client->Get("/api/v1/records")->body);
  ASSERT_EQ(records.size(), 3u);
  for (std::size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(records[i]["sample_id"], "V" + std::to_string(i));
    EXPECT_EQ(records[i]["operator"], "ada");
    EXPECT_EQ(records[i]["balance"]["identity"], "fake balance SN 42");
    EXPECT_EQ(records[i]["software_version"], "9.9.9-test");
    EXPECT_EQ(records[i]["outcome"], "done");
    if (i > 0) {
      EXPECT_EQ(records[i]["prev_sha256"], records[i - 1]["sha256"]);
      EXPECT_GE(records[i]["started_at"].get<std::string>(),
                records[i - 1]["ended_at"].get<std::string>());
    }
  }
  EXPECT_EQ(json::parse(r.client->Get("/api/v1/records?sample_id=V1")->body).size(), 1u);
  auto csv = r.client->Get("/api/v1/records.csv");
  EXPECT_EQ(csv->status, 200);
  EXPECT_EQ(csv->get_header_value("Content-Type"), "text/csv");
  EXPECT_EQ(std::count(csv->body.begin(), csv->body.end(), '\n'), 4);
  const json status = json::parse(r.client->Get("/api/v1/status")->body);
  EXPECT_EQ(status["queue_length"], 0);
  EXPECT_EQ(status["worker"], "idle");
  EXPECT_EQ(status["parts"][0]["value"], "fake cell");
  r.server->stop();
  granular::store::TrialStore store(r.store);
  EXPECT_TRUE(store.verify_records().ok());
  EXPECT_EQ(store.dispenses().size(), 3u);
}

TEST(ServerApi, AJobsToleranceDrivesItsDispenseAndIsInItsRecord) {
  Running r("tolerance");
  json body = valid_job("T1");
  body["tolerance_mg"] = 0.5;
  body["target_mg"] = 12.0;
  const std::int64_t id = json::parse(r.post_job(body)->body)["id"];
  const json j = r.wait_final(id);
  EXPECT_EQ(j["state"], "done") << j.dump();
  EXPECT_DOUBLE_EQ(j["tolerance_mg"].get<double>(), 0.5);
  EXPECT_NEAR(j["dispensed_mg"].get<double>(), 12.0, 0.5);
  const json records = json::parse(r.client->Get("/api/v1/records")->body);
  ASSERT_EQ(records.size(), 1u);
  EXPECT_DOUBLE_EQ(records[0]["tolerance_mg"].get<double>(), 0.5);
  // The OpenAPI document states the range every request has.
  const json doc = json::parse(r.client->Get("/api/v1/openapi.json")->body);
  const std::string text = doc.dump();
  EXPECT_NE(text.find("\"minimum\":0.2"), std::string::npos);
  r.server->stop();
  // The supervisor dispensed to it: its dispense record carries the job's tolerance, not the
  // cell's 1 mg.
  granular::store::TrialStore store(r.store);
  ASSERT_EQ(store.dispenses().size(), 1u);
  EXPECT_DOUBLE_EQ(store.dispenses()[0].tolerance_mg, 0.5);
}

TEST(ServerApi, UnknownJobIs404AndOnlyAQueuedJobCancels) {
  Running r("cancel");
  EXPECT_EQ(r.client->Get("/api/v1/jobs/999")->status, 404);
  EXPECT_EQ(r.client->Delete("/api/v1/jobs/999", r.auth())->status, 404);
  EXPECT_EQ(r.client->Get("/api/v1/nothing")->status, 404);
  r.gate.set(false);  // the first job's scoop waits: the second stays queued
  const std::int64_t first = json::parse(r.post_job(valid_job("A"))->body)["id"];
  const std::int64_t second = json::parse(r.post_job(valid_job("B"))->body)["id"];
  ASSERT_TRUE(r.gate.wait_until_waiting());
  EXPECT_EQ(r.job(first)["state"], "running");
  auto running = r.client->Delete(Running::fmt("/api/v1/jobs/", first), r.auth());
  EXPECT_EQ(running->status, 409);
  auto cancelled = r.client->Delete(Running::fmt("/api/v1/jobs/", second), r.auth());
  EXPECT_EQ(cancelled->status, 200);
  EXPECT_EQ(json::parse(cancelled->body)["state"], "cancelled");
  EXPECT_EQ(r.client->Delete(Running::fmt("/api/v1/jobs/", second), r.auth())->status, 409);
  r.gate.set(true);
  EXPECT_EQ(r.wait_final(first)["state"], "done");
  EXPECT_EQ(r.job(second)["state"], "cancelled");
  EXPECT_EQ(r.client->Delete(Running::fmt("/api/v1/jobs/", first), r.auth())->status, 409);
  EXPECT_EQ(json::parse(r.client->Get("/api/v1/records")->body).size(), 1u);
}

TEST(ServerApi, StopAbortsTheRunningJobAtTheNextSafePointAndTheNextRuns) {
  Running r("stop");
  EXPECT_EQ(json::parse(r.client->Post("/api/v1/stop", r.auth())->body)["stopping"], false);
  r.gate.set(false);
  const std::int64_t first = json::parse(r.post_job(valid_job("A"))->body)["id"];
  const std::int64_t second = json::parse(r.post_job(valid_job("B"))->body)["id"];
  ASSERT_TRUE(r.gate.wait_until_waiting());
  auto stop = r.client->Post("/api/v1/stop", r.auth());
  EXPECT_EQ(stop->status, 202);
  EXPECT_EQ(json::parse(stop->body)["job_id"], first);
  r.gate.set(true);  // the scoop under way finishes; the next safe point aborts
  const json aborted = r.wait_final(first);
  EXPECT_EQ(aborted["state"], "aborted");
  EXPECT_NE(aborted["message"].get<std::string>().find("stopped by the operator"),
            std::string::npos);
  EXPECT_EQ(r.wait_final(second)["state"], "done");
  const json records = json::parse(r.client->Get("/api/v1/records")->body);
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0]["outcome"], "aborted");
  EXPECT_FALSE(records[0]["within_tolerance"].get<bool>());
}

TEST(ServerApi, TheNewestPerceivedFrameIsServedAndAnnounced) {
  Running r("camera");
  // Before any analysis there is no frame.
  EXPECT_EQ(r.client->Get("/api/v1/camera/latest.png")->status, 404);
  std::vector<json> camera_events;
  std::mutex m;
  std::thread reader([&] {
    httplib::Client c("127.0.0.1", r.server->port());
    c.set_read_timeout(10, 0);
    std::string buffer;
    c.Get("/api/v1/events", [&](const char* data, std::size_t n) {
      buffer.append(data, n);
      std::size_t at;
      while ((at = buffer.find("\n\n")) != std::string::npos) {
        const std::string block = buffer.substr(0, at);
        buffer.erase(0, at + 2);
        if (block.find("event: camera\n") != std::string::npos) {
          std::lock_guard lock(m);
          camera_events.push_back(json::parse(block.substr(block.find("data: ") + 6)));
        }
        if (block.find("event: job\n") != std::string::npos &&
            block.find("\"state\":\"done\"") != std::string::npos)
          return false;
      }
      return true;
    });
  });
  std::this_thread::sleep_for(300ms);  // the reader is connected
  const std::int64_t id = json::parse(r.post_job(valid_job("C"))->body)["id"];
  EXPECT_EQ(r.wait_final(id)["state"], "done");
  reader.join();
  std::lock_guard lock(m);
  ASSERT_FALSE(camera_events.empty());
  // One event per analysis, numbered in order, each naming the job and a url for its frame.
  for (std::size_t i = 0; i < camera_events.size(); ++i) {
    EXPECT_EQ(camera_events[i]["seq"].get<int>(), static_cast<int>(i) + 1);
    EXPECT_EQ(camera_events[i]["job_id"].get<std::int64_t>(), id);
    EXPECT_EQ(camera_events[i]["width_px"], 4);
  }
  const json& last = camera_events.back();
  const httplib::Result png = r.client->Get(last["url"].get<std::string>());
  ASSERT_TRUE(png);
  EXPECT_EQ(png->status, 200);
  EXPECT_EQ(png->get_header_value("Content-Type"), "image/png");
  EXPECT_EQ(png->get_header_value("X-Frame-Seq"), std::to_string(last["seq"].get<int>()));
  const std::vector<std::uint8_t> expected = frame_bytes(last["seq"].get<int>());
  EXPECT_EQ(png->body, std::string(expected.begin(), expected.end()));
  EXPECT_EQ(r.client->Get("/api/v1/camera/latest.png?size=9")->status, 400);
}

TEST(ServerApi, EventsStreamJobPhaseAndScaleChanges) {
  Running r("events");
  std::vector<std::string> types;
  std::mutex m;
  std::thread reader([&] {
    httplib::Client c("127.0.0.1", r.server->port());
    c.set_read_timeout(10, 0);
    std::string buffer;
    c.Get("/api/v1/events", [&](const char* data, std::size_t n) {
      buffer.append(data, n);
      std::size_t at;
      while ((at = buffer.find("\n\n")) != std::string::npos) {
        const std::string block = buffer.substr(0, at);
        buffer.erase(0, at + 2);
        const auto e = block.find("event: ");
        if (e == std::string::npos) continue;
        const std::string type = block.substr(e + 7, block.find('\n', e) - e - 7);
        std::lock_guard lock(m);
        types.push_back(type);
        if (type == "job" && block.find("\"state\":\"done\"") != std::string::npos) return false;
      }
      return true;
    });
  });
  std::this_thread::sleep_for(300ms);  // the reader is connected
  const std::int64_t id = json::parse(r.post_job(valid_job("E"))->body)["id"];
  EXPECT_EQ(r.wait_final(id)["state"], "done");
  reader.join();
  std::lock_guard lock(m);
  auto count = [&](const std::string& t) { return std::count(types.begin(), types.end(), t); };
  EXPECT_GE(count("job"), 3);  // queued, running, done
  EXPECT_GE(count("phase"), 3);
  EXPECT_GE(count("joints"), 1);
  // At least 10 scale readings per second of the cell's time while the job ran.
  const json job = r.job(id);
  EXPECT_GE(count("scale"), static_cast<long>(10 * job["cell_duration_s"].get<double>()) - 2);
}

TEST(ServerApi, EveryRouteInTheOpenApiDocumentAnswers) {
  Running r("openapi");
  const std::int64_t id = json::parse(r.post_job(valid_job("O"))->body)["id"];
  r.wait_final(id);
  const json doc = json::parse(r.client->Get("/api/v1/openapi.json")->body);
  EXPECT_EQ(doc["openapi"].get<std::string>().substr(0, 2), "3.");
  const std::set<std::string> expected = {"post /api/v1/jobs",
                                          "get /api/v1/jobs",
                                          "get /api/v1/jobs/{id}",
                                          "delete /api/v1/jobs/{id}",
                                          "post /api/v1/stop",
                                          "get /api/v1/status",
                                          "get /api/v1/records",
                                          "get /api/v1/records.csv",
                                          "get /api/v1/events",
                                          "get /api/v1/openapi.json",
                                          "get /api/v1/camera/latest.png"};
  std::set<std::string> documented;
  for (const auto& [path, ops] : doc["paths"].items()) {
    for (const auto& [method, op] : ops.items()) {
      documented.insert(method + " " + path);
      std::string url = path;
      if (auto at = url.find("{id}"); at != std::string::npos)
        url.replace(at, 4, std::to_string(id));
      std::set<int> allowed;
      for (const auto& [code, resp] : op["responses"].items()) allowed.insert(std::stoi(code));
      if (method == "get" && path == "/api/v1/events") {
        int status = 0;
        r.client->Get(
            url,
            [&](const httplib::Response& resp) {
              status = resp.status;
              return true;
            },
            [](const char*, std::size_t) { return false; });  // the first bytes are enough
        EXPECT_TRUE(allowed.contains(status)) << method << " " << path << " " << status;
        continue;
      }
      auto request = [&]() {
        if (method == "post")
          return r.client->Post(url, r.auth(), path == "/api/v1/jobs" ? valid_job("P").dump() : "",
                                "application/json");
        if (method == "delete") return r.client->Delete(url, r.auth());
        return r.client->Get(url);
      };
      const httplib::Result res = request();
      ASSERT_TRUE(res) << method << " " << path;
      EXPECT_TRUE(allowed.contains(res->status)) << method << " " << path << " " << res->status;
      EXPECT_NE(res->status, 404) << method << " " << path;
      if (op.contains("security")) {  // a write without the token: 401, documented
        httplib::Result bare = method == "post" ? r.client->Post(url) : r.client->Delete(url);
        EXPECT_EQ(bare->status, 401) << method << " " << path;
        EXPECT_TRUE(allowed.contains(401));
      }
    }
  }
  for (const std::string& e : expected) EXPECT_TRUE(documented.contains(e)) << e;
}
