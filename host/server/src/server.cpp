#include "granular/server/server.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <httplib.h>
#include <openssl/crypto.h>
#include <openssl/rand.h>
#include <sys/stat.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <mutex>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "granular/common/errors.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/strategy.hpp"
#include "job_runner.hpp"
#include "json_views.hpp"

namespace granular::server {

using nlohmann::json;

namespace {

/// A request the API refuses: HTTP status, message, and the field it names (if any).
struct ApiError {
  int status = 400;
  std::string message;
  std::string field;
};

void send_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(), "application/json");
}

void send_error(httplib::Response& res, const ApiError& e) {
  json body = {{"error", e.message}, {"status", e.status}};
  if (!e.field.empty()) body["field"] = e.field;
  send_json(res, e.status, body);
}

/// One route: what the OpenAPI document says of it and how it is answered.
struct Route {
  std::string method;   ///< "get", "post", "delete"
  std::string path;     ///< OpenAPI form: /api/v1/jobs/{id}
  std::string pattern;  ///< cpp-httplib's regex
  bool write = false;   ///< needs the Bearer token
  std::string summary;
  std::vector<int> answers;  ///< the statuses it can answer
  json request_schema;       ///< null: no body
  std::string content_type = "application/json";
  std::function<void(const httplib::Request&, httplib::Response&)> handler;
};

constexpr std::size_t kHttpThreads = 32;

const std::regex kSampleIdChars("[A-Za-z0-9._-]+");
const std::regex kIsoTime(R"(\d{4}-\d{2}-\d{2}(T\d{2}:\d{2}(:\d{2})?Z?)?)");

bool printable(const std::string& s) {
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f) return false;
  }
  return true;
}

std::pair<std::string, int> parse_listen(const std::string& listen) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos || colon == 0)
    throw UsageError("--listen " + listen + ": expected HOST:PORT");
  std::string host = listen.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  const std::string port_text = listen.substr(colon + 1);
  int port = -1;
  try {
    std::size_t used = 0;
    port = std::stoi(port_text, &used);
    if (used != port_text.size()) port = -1;
  } catch (const std::exception&) {
    port = -1;
  }
  if (port < 0 || port > 65535)
    throw UsageError("--listen " + listen + ": the port must be 0..65535");
  return {host, port};
}

const char* status_text(int status) {
  switch (status) {
    case 200:
      return "OK";
    case 201:
      return "Created";
    case 202:
      return "Accepted";
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 409:
      return "Conflict";
    case 413:
      return "Payload Too Large";
    case 500:
      return "Internal Server Error";
    default:
      return "Error";
  }
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

}  // namespace

std::filesystem::path default_token_path() {
  if (const char* xdg = std::getenv("XDG_STATE_HOME"); xdg && *xdg)
    return std::filesystem::path(xdg) / "granular" / "token";
  if (const char* home = std::getenv("HOME"); home && *home)
    return std::filesystem::path(home) / ".local" / "state" / "granular" / "token";
  return "granular-token";
}

std::string load_or_create_token(const std::filesystem::path& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    std::error_code ec;
    if (path.has_parent_path()) {
      std::filesystem::create_directories(path.parent_path(), ec);
      ::chmod(path.parent_path().c_str(), 0700);
    }
    unsigned char bytes[32];
    if (RAND_bytes(bytes, sizeof bytes) != 1) throw CellFault("no random bytes for the token");
    std::string token;
    for (unsigned char b : bytes) token += fmt::format("{:02x}", b);
    // Written whole under another name with mode 0600, then renamed: never half a token,
    // never readable by others.
    const std::string partial = path.string() + ".partial";
    const int fd = ::open(partial.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    if (fd < 0) throw UsageError("cannot create the token file " + path.string());
    const std::string line = token + "\n";
    const bool written = ::write(fd, line.data(), line.size()) == static_cast<ssize_t>(line.size());
    ::fsync(fd);
    ::close(fd);
    if (!written || ::rename(partial.c_str(), path.c_str()) != 0)
      throw UsageError("cannot write the token file " + path.string());
    return token;
  }
  if ((st.st_mode & 077) != 0)
    throw UsageError(fmt::format("token file {} may be read by others (mode {:o}); chmod 600 it",
                                 path.string(), st.st_mode & 0777));
  std::ifstream in(path);
  std::string token;
  std::getline(in, token);
  if (token.size() < 16)
    throw UsageError("token file " + path.string() + " holds no token (16 characters or more)");
  return token;
}

struct DosingServer::Impl {
  ServeOptions options;
  supervisor::CellBackends backends;
  std::unique_ptr<CellStop> stop;
  supervisor::CellConfig config;
  std::string host;
  int requested_port = 0;
  int bound_port = 0;
  std::filesystem::path token_path;
  std::string token;
  int interrupted = 0;

  std::mutex store_mutex;  // the HTTP threads' one connection
  std::unique_ptr<store::TrialStore> store;
  EventHub hub;
  std::unique_ptr<detail::JobRunner> runner;
  httplib::Server http;
  std::thread http_thread;
  std::vector<Route> routes;
  std::mutex stop_mutex;
  std::condition_variable stopped_cv;
  bool stopped = false;
  bool started = false;

  Impl(ServeOptions o, supervisor::CellBackends b, std::unique_ptr<CellStop> s)
      : options(std::move(o)), backends(std::move(b)), stop(std::move(s)) {
    if (!stop) throw std::invalid_argument("DosingServer: no CellStop");
    std::tie(host, requested_port) = parse_listen(options.listen);
    config = options.cell_file.empty() ? supervisor::builtin_simulated_cell()
                                       : supervisor::load_cell_file(options.cell_file);
    token_path = options.token_file.empty() ? default_token_path() : options.token_file;
    token = load_or_create_token(token_path);
    store = std::make_unique<store::TrialStore>(options.store_file);
    interrupt_running_jobs();
    runner = std::make_unique<detail::JobRunner>(options, backends, config, *stop, hub);
    build_routes();
  }

  /// Jobs a crash left running: never run again, each closed with its record.
  void interrupt_running_jobs() {
    for (store::Job job : store->jobs_in(store::JobState::running)) {
      job.state = store::JobState::interrupted;
      job.message =
          "the server stopped while this job ran (a crash or a kill); it is not run again";
      store::DosingRecord r;
      r.sample_id = job.sample_id;
      r.operator_name = job.operator_name;
      r.lot = job.lot;
      r.material = config.material.name;
      r.target_mg = job.target_mg;
      r.tolerance_mg = job.tolerance_mg;
      r.target_position = job.target_position;
      r.strategy = job.strategy;
      r.balance_identity = "unknown: the dose was interrupted";
      r.software_version = options.software_version;
      store->finish_job(job, r);
      ++interrupted;
    }
  }

  [[nodiscard]] int target_positions() const { return config.target_count(); }

  // ---- requests -------------------------------------------------------------------------

  [[nodiscard]] bool authorised(const httplib::Request& req) const {
    const std::string header = req.get_header_value("Authorization");
    const std::string prefix = "Bearer ";
    if (header.rfind(prefix, 0) != 0) return false;
    const std::string given = header.substr(prefix.size());
    return given.size() == token.size() &&
           CRYPTO_memcmp(given.data(), token.data(), token.size()) == 0;
  }

  static void refuse_unknown_params(const httplib::Request& req,
                                    std::initializer_list<const char*> known) {
    for (const auto& [name, value] : req.params) {
      bool ok = false;
      for (const char* k : known) ok = ok || name == k;
      if (!ok) throw ApiError{400, "unknown query parameter " + name, name};
    }
  }

  store::Job job_from_body(const std::string& body) const {
    json j;
    try {
      j = json::parse(body);
    } catch (const json::exception& e) {
      throw ApiError{400, std::string("the body is not JSON: ") + e.what(), "body"};
    }
    if (!j.is_object()) throw ApiError{400, "the body must be a JSON object", "body"};
    static const std::set<std::string> known = {
        "sample_id", "target_mg", "tolerance_mg", "target_position", "operator", "lot", "strategy"};
    for (const auto& [key, value] : j.items())
      if (!known.contains(key)) throw ApiError{400, "unknown field " + key, key};
    store::Job job;
    // sample_id
    if (!j.contains("sample_id")) throw ApiError{400, "sample_id is required", "sample_id"};
    if (!j["sample_id"].is_string()) throw ApiError{400, "sample_id must be a string", "sample_id"};
    job.sample_id = j["sample_id"];
    if (job.sample_id.empty() || job.sample_id.size() > kMaxSampleIdLength ||
        !std::regex_match(job.sample_id, kSampleIdChars))
      throw ApiError{
          400,
          fmt::format("sample_id must be 1-{} characters of A-Z a-z 0-9 . _ -", kMaxSampleIdLength),
          "sample_id"};
    // target_mg
    if (!j.contains("target_mg")) throw ApiError{400, "target_mg is required", "target_mg"};
    if (!j["target_mg"].is_number()) throw ApiError{400, "target_mg must be a number", "target_mg"};
    job.target_mg = j["target_mg"];
    if (!(job.target_mg >= config.limits.min_target_mg &&
          job.target_mg <= config.limits.max_target_mg))
      throw ApiError{400,
                     fmt::format("target_mg must be {}-{} mg", config.limits.min_target_mg,
                                 config.limits.max_target_mg),
                     "target_mg"};
    // tolerance_mg
    job.tolerance_mg = config.tolerance_mg;
    if (j.contains("tolerance_mg")) {
      if (!j["tolerance_mg"].is_number())
        throw ApiError{400, "tolerance_mg must be a number", "tolerance_mg"};
      job.tolerance_mg = j["tolerance_mg"];
      if (!(job.tolerance_mg >= kMinToleranceMg && job.tolerance_mg <= kMaxToleranceMg))
        throw ApiError{
            400, fmt::format("tolerance_mg must be {}-{} mg", kMinToleranceMg, kMaxToleranceMg),
            "tolerance_mg"};
    }
    // target_position
    if (j.contains("target_position")) {
      if (!j["target_position"].is_number_integer())
        throw ApiError{400, "target_position must be an integer", "target_position"};
      const auto position = j["target_position"].get<std::int64_t>();
      if (position < 0 || position >= target_positions())
        throw ApiError{
            400,
            fmt::format("target_position must be 0-{} (the cell's rack)", target_positions() - 1),
            "target_position"};
      job.target_position = static_cast<int>(position);
    }
    // operator, lot
    for (const char* key : {"operator", "lot"}) {
      if (!j.contains(key)) continue;
      if (!j[key].is_string()) throw ApiError{400, std::string(key) + " must be a string", key};
      const std::string text = j[key];
      if (text.size() > kMaxTextLength || !printable(text))
        throw ApiError{
            400, fmt::format("{} must be at most {} printable characters", key, kMaxTextLength),
            key};
      (std::string(key) == "operator" ? job.operator_name : job.lot) = text;
    }
    // strategy
    job.strategy = "gpr";
    if (j.contains("strategy")) {
      if (!j["strategy"].is_string()) throw ApiError{400, "strategy must be a string", "strategy"};
      job.strategy = j["strategy"];
      try {
        const supervisor::Strategy s = supervisor::strategy_from_string(job.strategy);
        if (supervisor::reads_truth(s) && !config.simulated())
          throw ApiError{400, "the oracle strategy needs the simulated cell", "strategy"};
      } catch (const ApiError&) {
        throw;
      } catch (const std::exception& e) {
        throw ApiError{400, e.what(), "strategy"};
      }
    }
    return job;
  }

  static std::int64_t id_of(const httplib::Request& req) {
    try {
      return std::stoll(req.matches[1]);
    } catch (const std::exception&) {
      throw ApiError{404, "no such job", "id"};
    }
  }

  store::RecordsFilter records_filter(const httplib::Request& req) const {
    refuse_unknown_params(req, {"since", "sample_id"});
    store::RecordsFilter f;
    f.since = req.get_param_value("since");
    f.sample_id = req.get_param_value("sample_id");
    if (req.has_param("since") && !std::regex_match(f.since, kIsoTime))
      throw ApiError{400, "since must be an ISO 8601 UTC time, YYYY-MM-DD[THH:MM:SSZ]", "since"};
    if (req.has_param("sample_id") &&
        (f.sample_id.empty() || f.sample_id.size() > kMaxSampleIdLength ||
         !std::regex_match(f.sample_id, kSampleIdChars)))
      throw ApiError{400, "sample_id must be 1-64 characters of A-Z a-z 0-9 . _ -", "sample_id"};
    return f;
  }

  json status_json() {
    const detail::RunnerStatus rs = runner->status();
    json parts = json::array();
    for (const auto& [name, value] : rs.parts) parts.push_back({{"name", name}, {"value", value}});
    json current;
    std::size_t queued = 0;
    {
      std::lock_guard lock(store_mutex);
      if (rs.job_id)
        if (auto job = store->job(*rs.job_id)) current = detail::job_json(*job);
      queued = store->jobs_in(store::JobState::queued).size();
    }
    return {
        {"cell",
         {{"name", config.name},
          {"kind", config.kind},
          {"material", config.material.name},
          {"tolerance_mg", config.tolerance_mg},
          {"min_target_mg", config.limits.min_target_mg},
          {"max_target_mg", config.limits.max_target_mg},
          {"target_positions", target_positions()}}},
        {"parts", parts},
        {"worker", rs.worker},
        {"error", rs.error},
        {"models_ready", rs.models_ready},
        {"current_job", current},
        {"phase", rs.phase.empty() ? json() : json(rs.phase)},
        {"queue_length", queued},
        {"stop_pending", stop->pending()},
        {"cell_time_s", rs.cell_time_s},
        {"last_event_id", hub.last_id()},
        {"software_version", options.software_version},
    };
  }

  // ---- routes ---------------------------------------------------------------------------

  void build_routes() {
    const json job_schema = {
        {"type", "object"},
        {"additionalProperties", false},
        {"required", {"sample_id", "target_mg"}},
        {"properties",
         {{"sample_id",
           {{"type", "string"},
            {"pattern", "^[A-Za-z0-9._-]{1,64}$"},
            {"description", "the vial's sample id"}}},
          {"target_mg",
           {{"type", "number"},
            {"minimum", config.limits.min_target_mg},
            {"maximum", config.limits.max_target_mg}}},
          {"tolerance_mg",
           {{"type", "number"},
            {"minimum", kMinToleranceMg},
            {"maximum", kMaxToleranceMg},
            {"default", config.tolerance_mg},
            {"description",
             "+/- mg around the target that counts as a hit; the dispense works to it (its "
             "stop rules, pour plan and shakes) and the dosing record holds it"}}},
          {"target_position",
           {{"type", "integer"},
            {"minimum", 0},
            {"maximum", target_positions() - 1},
            {"default", 0}}},
          {"operator", {{"type", "string"}, {"maxLength", kMaxTextLength}}},
          {"lot", {{"type", "string"}, {"maxLength", kMaxTextLength}}},
          {"strategy",
           {{"type", "string"},
            {"enum", {"gpr", "baseline", "baseline-saturate", "gpr-no-pour", "oracle"}},
            {"default", "gpr"}}}}}};

    routes.push_back({"post",
                      "/api/v1/jobs",
                      "/api/v1/jobs",
                      true,
                      "Queue a dosing job",
                      {201, 400, 401, 413},
                      job_schema,
                      "application/json",
                      [this](const httplib::Request& req, httplib::Response& res) {
                        store::Job job = job_from_body(req.body);
                        {
                          std::lock_guard lock(store_mutex);
                          job.id = store->add_job(job);
                          job = *store->job(job.id);
                        }
                        hub.publish("job", detail::job_json(job).dump());
                        runner->notify();
                        res.set_header("Location", fmt::format("/api/v1/jobs/{}", job.id));
                        send_json(res, 201, detail::job_json(job));
                      }});
    routes.push_back({"get",
                      "/api/v1/jobs",
                      "/api/v1/jobs",
                      false,
                      "All jobs, oldest first",
                      {200, 400},
                      nullptr,
                      "application/json",
                      [this](const httplib::Request& req, httplib::Response& res) {
                        refuse_unknown_params(req, {"state"});
                        std::vector<store::Job> jobs;
                        {
                          std::lock_guard lock(store_mutex);
                          if (req.has_param("state")) {
                            store::JobState state{};
                            try {
                              state = store::job_state_from_string(req.get_param_value("state"));
                            } catch (const std::exception& e) {
                              throw ApiError{400, e.what(), "state"};
                            }
                            jobs = store->jobs_in(state);
                          } else {
                            jobs = store->jobs();
                          }
                        }
                        json out = json::array();
                        for (const auto& j : jobs) out.push_back(detail::job_json(j));
                        send_json(res, 200, out);
                      }});
    routes.push_back({"get",
                      "/api/v1/jobs/{id}",
                      R"(/api/v1/jobs/(\d+))",
                      false,
                      "One job",
                      {200, 404},
                      nullptr,
                      "application/json",
                      [this](const httplib::Request& req, httplib::Response& res) {
                        const std::int64_t id = id_of(req);
                        std::optional<store::Job> job;
                        {
                          std::lock_guard lock(store_mutex);
                          job = store->job(id);
                        }
                        if (!job) throw ApiError{404, fmt::format("no job {}", id), "id"};
                        send_json(res, 200, detail::job_json(*job));
                      }});
    routes.push_back({"delete",
                      "/api/v1/jobs/{id}",
                      R"(/api/v1/jobs/(\d+))",
                      true,
                      "Cancel a queued job (409 if it is not queued)",
                      {200, 401, 404, 409},
                      nullptr,
                      "application/json",
                      [this](const httplib::Request& req, httplib::Response& res) {
                        const std::int64_t id = id_of(req);
                        store::Job job;
                        {
                          std::lock_guard lock(store_mutex);
                          const auto found = store->job(id);
                          if (!found) throw ApiError{404, fmt::format("no job {}", id), "id"};
                          if (!store->cancel_job(id))
                            throw ApiError{409,
                                           fmt::format("job {} is {}: only a queued job can be "
                                                       "cancelled",
                                                       id, store::to_string(found->state)),
                                           "id"};
                          job = *store->job(id);
                        }
                        hub.publish("job", detail::job_json(job).dump());
                        send_json(res, 200, detail::job_json(job));
                      }});
    routes.push_back(
        {"post",
         "/api/v1/stop",
         "/api/v1/stop",
         true,
         "Stop the running job at its next safe point (aborted; motor off)",
         {202, 200, 401},
         nullptr,
         "application/json",
         [this](const httplib::Request&, httplib::Response& res) {
           const detail::RunnerStatus rs = runner->status();
           if (!rs.job_id) {
             send_json(res, 200, {{"stopping", false}, {"message", "no job is running"}});
             return;
           }
           stop->request("POST /api/v1/stop");
           hub.publish("stop", json({{"job_id", *rs.job_id}}).dump());
           send_json(res, 202, {{"stopping", true}, {"job_id", *rs.job_id}});
         }});
    routes.push_back({"get",
                      "/api/v1/status",
                      "/api/v1/status",
                      false,
                      "Cell parts, current job and phase, queue length",
                      {200},
                      nullptr,
                      "application/json",
                      [this](const httplib::Request&, httplib::Response& res) {
                        send_json(res, 200, status_json());
                      }});
    routes.push_back({"get",
                      "/api/v1/records",
                      "/api/v1/records",
                      false,
                      "Dosing records (since=ISO time, sample_id=ID), a JSON array",
                      {200, 400},
                      nullptr,
                      "application/json",
                      [this](const httplib::Request& req, httplib::Response& res) {
                        const store::RecordsFilter filter = records_filter(req);
                        std::string text = "[";
                        {
                          std::lock_guard lock(store_mutex);
                          const auto records = store->dosing_records(filter);
                          for (std::size_t i = 0; i < records.size(); ++i)
                            text += (i ? "," : "") + store::dosing_record_json(records[i]);
                        }
                        res.status = 200;
                        res.set_content(text + "]", "application/json");
                      }});
    routes.push_back({"get",
                      "/api/v1/records.csv",
                      R"(/api/v1/records\.csv)",
                      false,
                      "Dosing records as CSV",
                      {200, 400},
                      nullptr,
                      "text/csv",
                      [this](const httplib::Request& req, httplib::Response& res) {
                        const store::RecordsFilter filter = records_filter(req);
                        std::ostringstream csv;
                        {
                          std::lock_guard lock(store_mutex);
                          store->export_records_csv(csv, filter);
                        }
                        res.status = 200;
                        res.set_header("Content-Disposition",
                                       "attachment; filename=\"dosing-records.csv\"");
                        res.set_content(csv.str(), "text/csv");
                      }});
    routes.push_back(
        {"get",
         "/api/v1/events",
         "/api/v1/events",
         false,
         "Server-sent events: job, phase, progress, scale (>= 10 a second of cell "
         "time while a job runs), joints, camera (a frame was perceived), stop",
         {200},
         nullptr,
         "text/event-stream",
         [this](const httplib::Request& req, httplib::Response& res) {
           std::uint64_t last = hub.last_id();
           if (req.has_header("Last-Event-ID")) {
             try {
               last = std::stoull(req.get_header_value("Last-Event-ID"));
             } catch (const std::exception&) {
               throw ApiError{400, "Last-Event-ID must be a number", "Last-Event-ID"};
             }
           }
           auto cursor = std::make_shared<std::uint64_t>(last);
           res.set_header("Cache-Control", "no-cache");
           res.set_chunked_content_provider(
               "text/event-stream", [this, cursor](std::size_t, httplib::DataSink& sink) {
                 const auto events = hub.after(*cursor, std::chrono::milliseconds(500));
                 if (hub.closed()) return false;
                 std::string text;
                 for (const Event& e : events) {
                   text += fmt::format("id: {}\nevent: {}\ndata: {}\n\n", e.id, e.type, e.data);
                   *cursor = e.id;
                 }
                 if (text.empty()) text = ": keepalive\n\n";
                 return sink.write(text.data(), text.size());
               });
         }});
    routes.push_back(
        {"get",
         "/api/v1/camera/latest.png",
         R"(/api/v1/camera/latest\.png)",
         false,
         "The newest frame perception analysed, with its overlay (floor, material outline, "
         "clusters, scooping path in green, numbered strokes in red); 404 before the first. "
         "seq=N is accepted and ignored (a cache breaker, as the camera event's url has it)",
         {200, 400, 404},
         nullptr,
         "image/png",
         [this](const httplib::Request& req, httplib::Response& res) {
           refuse_unknown_params(req, {"seq"});
           const auto frame = runner->latest_frame();
           if (!frame)
             throw ApiError{404, "no frame has been perceived yet (one is taken at each assess)",
                            ""};
           res.status = 200;
           res.set_header("Cache-Control", "no-store");
           res.set_header("X-Frame-Seq", std::to_string(frame->seq));
           if (frame->job_id) res.set_header("X-Job-Id", std::to_string(*frame->job_id));
           res.set_content(std::string(frame->frame.png.begin(), frame->frame.png.end()),
                           "image/png");
         }});
    routes.push_back({"get",
                      "/api/v1/openapi.json",
                      R"(/api/v1/openapi\.json)",
                      false,
                      "This document",
                      {200},
                      nullptr,
                      "application/json",
                      [this](const httplib::Request&, httplib::Response& res) {
                        res.status = 200;
                        res.set_content(openapi().dump(2), "application/json");
                      }});
    add_page_routes();

    for (const Route& r : routes) {
      auto handler = [this, &r](const httplib::Request& req, httplib::Response& res) {
        try {
          if (r.write && !authorised(req)) {
            res.set_header("WWW-Authenticate", "Bearer");
            throw ApiError{401,
                           "this request needs Authorization: Bearer TOKEN (the token file "
                           "the server printed at start)",
                           "Authorization"};
          }
          r.handler(req, res);
        } catch (const ApiError& e) {
          send_error(res, e);
        } catch (const std::exception& e) {
          send_error(res, ApiError{500, e.what(), ""});
        }
      };
      if (r.method == "get")
        http.Get(r.pattern, handler);
      else if (r.method == "post")
        http.Post(r.pattern, handler);
      else if (r.method == "delete")
        http.Delete(r.pattern, handler);
    }
    http.set_payload_max_length(kMaxBodyBytes);
    // Each event stream holds a thread for as long as its client listens: a pool wide enough
    // that a few open pages never starve the API's short requests.
    http.new_task_queue = [] { return new httplib::ThreadPool(kHttpThreads); };
    http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
      if (!res.body.empty()) return;
      const std::string message = res.status == 413   ? "the body is larger than 64 KiB"
                                  : res.status == 404 ? "no such resource"
                                                      : status_text(res.status);
      send_error(res, ApiError{res.status, message, res.status == 413 ? "body" : ""});
    });
  }

  /// The operator page: a fixed list of files from the installed web directory (no path
  /// from a request ever reaches the file system).
  void add_page_routes() {
    if (options.web_dir.empty()) return;
    struct File {
      std::string url, name, type;
    };
    for (const File& f : {File{"/", "index.html", "text/html; charset=utf-8"},
                          File{"/app.js", "app.js", "text/javascript"},
                          File{"/style.css", "style.css", "text/css"}}) {
      const std::filesystem::path file = options.web_dir / f.name;
      std::string pattern =
          f.url == "/" ? "/" : std::regex_replace(f.url, std::regex(R"(\.)"), R"(\.)");
      routes.push_back({"get",
                        f.url,
                        pattern,
                        false,
                        "The operator page: " + f.name,
                        {200, 404},
                        nullptr,
                        f.type,
                        [file, type = f.type](const httplib::Request&, httplib::Response& res) {
                          std::ifstream in(file, std::ios::binary);
                          if (!in) throw ApiError{404, "the operator page is not installed", ""};
                          std::ostringstream text;
                          text << in.rdbuf();
                          res.status = 200;
                          res.set_content(text.str(), type);
                        }});
    }
  }

  json openapi() const {
    json paths = json::object();
    for (const Route& r : routes) {
      json op = {{"summary", r.summary}, {"operationId", r.method + r.path}};
      json responses = json::object();
      for (int status : r.answers) {
        const std::string type = status < 300 ? r.content_type : "application/json";
        responses[std::to_string(status)] = {{"description", status_text(status)},
                                             {"content", {{type, json::object()}}}};
      }
      op["responses"] = responses;
      if (r.write) op["security"] = json::array({{{"bearer", json::array()}}});
      if (!r.request_schema.is_null())
        op["requestBody"] = {{"required", true},
                             {"content", {{"application/json", {{"schema", r.request_schema}}}}}};
      if (r.path.find("{id}") != std::string::npos)
        op["parameters"] = json::array({{{"name", "id"},
                                         {"in", "path"},
                                         {"required", true},
                                         {"schema", {{"type", "integer"}}}}});
      if (r.path == "/api/v1/records" || r.path == "/api/v1/records.csv")
        op["parameters"] = json::array(
            {{{"name", "since"},
              {"in", "query"},
              {"schema", {{"type", "string"}, {"format", "date-time"}}}},
             {{"name", "sample_id"}, {"in", "query"}, {"schema", {{"type", "string"}}}}});
      paths[r.path][r.method] = op;
    }
    return {{"openapi", "3.0.3"},
            {"info",
             {{"title", "granular dosing server"},
              {"version", options.software_version.empty() ? "0" : options.software_version},
              {"description",
               "Dosing jobs on one cell, run one at a time; append-only, hash-chained dosing "
               "records. Writes need Authorization: Bearer TOKEN; bodies are at most 64 KiB."}}},
            {"components",
             {{"securitySchemes", {{"bearer", {{"type", "http"}, {"scheme", "bearer"}}}}}}},
            {"paths", paths}};
  }
};

DosingServer::DosingServer(ServeOptions options, supervisor::CellBackends backends,
                           std::unique_ptr<CellStop> stop)
    : impl_(std::make_unique<Impl>(std::move(options), std::move(backends), std::move(stop))) {}

DosingServer::~DosingServer() {
  stop();
}

void DosingServer::start() {
  Impl& i = *impl_;
  if (i.started) return;
  if (!is_loopback(i.host))
    std::fprintf(stderr,
                 "granular serve: listening on %s, not a loopback address: anyone who can reach "
                 "it can read the records (writes still need the token)\n",
                 i.host.c_str());
  if (i.requested_port == 0)
    i.bound_port = i.http.bind_to_any_port(i.host);
  else
    i.bound_port = i.http.bind_to_port(i.host, i.requested_port) ? i.requested_port : -1;
  if (i.bound_port <= 0)
    throw UsageError(
        fmt::format("cannot listen on {}: address in use or not local", i.options.listen));
  i.started = true;
  i.runner->start();
  i.http_thread = std::thread([&i] { i.http.listen_after_bind(); });
}

void DosingServer::wait() {
  std::unique_lock lock(impl_->stop_mutex);
  impl_->stopped_cv.wait(lock, [&] { return impl_->stopped; });
}

void DosingServer::stop() {
  Impl& i = *impl_;
  {
    std::lock_guard lock(i.stop_mutex);
    if (i.stopped) return;
    i.stopped = true;
  }
  i.runner->shutdown();
  i.hub.close();
  i.http.stop();
  if (i.http_thread.joinable()) i.http_thread.join();
  i.stopped_cv.notify_all();
}

int DosingServer::port() const {
  return impl_->bound_port;
}

std::string DosingServer::url() const {
  const std::string& h = impl_->host;
  return fmt::format("http://{}:{}/", h.find(':') != std::string::npos ? "[" + h + "]" : h,
                     impl_->bound_port);
}

const std::filesystem::path& DosingServer::token_file() const {
  return impl_->token_path;
}

std::string DosingServer::openapi_json() const {
  return impl_->openapi().dump(2);
}

int DosingServer::interrupted_at_start() const {
  return impl_->interrupted;
}

}  // namespace granular::server
