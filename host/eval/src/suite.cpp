#include "granular/eval/suite.hpp"

#include <fmt/format.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "granular/common/errors.hpp"
#include "granular/eval/seed_streams.hpp"

namespace granular::eval {

namespace {

struct PaperRow {
  double target_mg, container_mg;
  PaperResult result;
};

// The paper's Table 3 (Kang et al., section 8.2).
const std::array<PaperRow, 10> kPaperTable3{{
    {50, 2086, {50.5, 65, 17, 3, 45}},
    {30, 1035, {30.9, 44, 27, 8, 9}},
    {95, 2028, {95.4, 24, 0, 12, 12}},
    {60, 1020, {59.5, 32, 15, 5, 12}},
    {75, 1202, {74.4, 110, 74, 3, 33}},
    {40, 1776, {40.8, 107, 89, 14, 4}},
    {100, 1700, {99.2, 29, 10, 5, 14}},
    {150, 2129, {149.7, 37, 12, 4, 21}},
    {170, 3017, {169.2, 89, 0, 25, 64}},
    {200, 3004, {200.3, 67, 21, 6, 40}},
}};

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string::npos) return {};
  const auto last = s.find_last_not_of(" \t\r");
  return s.substr(first, last - first + 1);
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(trim(field));
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

double parse_positive(const std::string& text, const std::string& where) {
  double value = 0;
  const char* begin = text.data();
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  if (text.empty() || ec != std::errc{} || ptr != end)
    throw UsageError(fmt::format("{}: '{}' is not a number", where, text));
  if (!std::isfinite(value)) throw UsageError(fmt::format("{}: {} is not finite", where, text));
  if (!(value > 0)) throw UsageError(fmt::format("{}: {} must be > 0", where, text));
  return value;
}

std::uint64_t parse_seed(const std::string& text, const std::string& where) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc{} || ptr != end)
    throw UsageError(fmt::format("{}: '{}' is not a non-negative integer seed", where, text));
  return value;
}

}  // namespace

std::vector<BenchRequest> paper_suite() {
  std::vector<BenchRequest> suite;
  int i = 0;
  for (const auto& row : kPaperTable3) {
    ++i;
    suite.push_back({i, row.target_mg, row.container_mg,
                     world_seed(SeedStream::paper, 1, static_cast<std::uint64_t>(i))});
  }
  return suite;
}

const std::vector<PaperResult>& paper_results() {
  static const std::vector<PaperResult> results = [] {
    std::vector<PaperResult> r;
    for (const auto& row : kPaperTable3) r.push_back(row.result);
    return r;
  }();
  return results;
}

namespace {

/// Targets uniform in [min_target_mg, max_target_mg].
std::vector<BenchRequest> drawn_suite(SeedStream stream, int n, std::uint64_t seed,
                                      double min_target_mg = 20.0, double max_target_mg = 200.0) {
  if (n < 1 || n > 100000)
    throw UsageError(fmt::format("{} suite: {} requests: must be 1..100000", to_string(stream), n));
  (void)world_seed(stream, seed, 0);  // refuses a seed out of the stream's range
  // The draw of targets and containers has a stream of its own too (the random stream keeps
  // the draw it always had).
  const std::uint64_t mix =
      stream == SeedStream::random ? 0 : static_cast<std::uint64_t>(stream) * 0xD1B54A32D192ED03ULL;
  std::mt19937_64 rng((seed * 0x9E3779B97F4A7C15ULL + 11) ^ mix);
  std::uniform_real_distribution<double> target(min_target_mg, max_target_mg);
  std::uniform_real_distribution<double> edge(1000.0, 3000.0);
  std::uniform_real_distribution<double> regular(3000.0, 3500.0);
  std::vector<BenchRequest> suite;
  for (int i = 1; i <= n; ++i) {
    const double t = std::round(target(rng) * 10.0) / 10.0;
    const double c = std::round((i % 5 == 0 ? regular(rng) : edge(rng)));
    suite.push_back({i, t, c, world_seed(stream, seed, static_cast<std::uint64_t>(i))});
  }
  return suite;
}

}  // namespace

std::vector<BenchRequest> thin_suite(int n, std::uint64_t seed) {
  if (n < 1 || n > 100000)
    throw UsageError(fmt::format("thin suite: {} requests: must be 1..100000", n));
  (void)world_seed(SeedStream::thin, seed, 0);  // refuses a seed out of the stream's range
  // Thin sources only: little material left, spread thin, every request an edge case.
  std::mt19937_64 rng((seed * 0x9E3779B97F4A7C15ULL + 11) ^
                      (static_cast<std::uint64_t>(SeedStream::thin) * 0xD1B54A32D192ED03ULL));
  std::uniform_real_distribution<double> target(100.0, 200.0);
  std::uniform_real_distribution<double> source(1000.0, 1400.0);
  std::vector<BenchRequest> suite;
  for (int i = 1; i <= n; ++i) {
    const double t = std::round(target(rng) * 10.0) / 10.0;
    const double c = std::round(source(rng));
    suite.push_back({i, t, c, world_seed(SeedStream::thin, seed, static_cast<std::uint64_t>(i))});
  }
  return suite;
}

std::vector<BenchRequest> small_suite(int n, std::uint64_t seed) {
  return drawn_suite(SeedStream::small, n, seed, 5.0, 20.0);
}

std::optional<int> counted_suite(const std::string& suite, const std::string& prefix, int max_n) {
  if (suite.rfind(prefix, 0) != 0) return std::nullopt;
  const std::string n = suite.substr(prefix.size());
  int value = 0;
  try {
    std::size_t used = 0;
    value = std::stoi(n, &used);
    if (used != n.size()) value = 0;
  } catch (const std::exception&) {
    value = 0;
  }
  if (value < 1 || value > max_n)
    throw UsageError(fmt::format("--suite {}: N must be 1..{}", suite, max_n));
  return value;
}

std::vector<BenchRequest> transfer_suite(int n) {
  return drawn_suite(SeedStream::transfer, n, 1);
}

std::vector<BenchRequest> random_suite(int n, std::uint64_t seed) {
  return drawn_suite(SeedStream::random, n, seed);
}

std::vector<BenchRequest> heldout_suite(int n) {
  return drawn_suite(SeedStream::heldout, n, 1);
}

std::vector<BenchRequest> tuning_suite(int n, std::uint64_t seed) {
  return drawn_suite(SeedStream::tuning, n, seed);
}

std::vector<BenchRequest> parse_suite_csv(const std::string& text, const std::string& origin) {
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  std::map<std::string, std::size_t> column;
  std::size_t header_fields = 0;
  std::vector<BenchRequest> suite;
  const std::array<const char*, 3> required{"target_mg", "container_mg", "seed"};
  while (std::getline(in, line)) {
    ++line_no;
    const std::string t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    const auto fields = split(t);
    if (column.empty()) {
      for (std::size_t i = 0; i < fields.size(); ++i) column.emplace(fields[i], i);
      for (const char* name : required)
        if (!column.count(name))
          throw UsageError(
              fmt::format("suite {} line {}: the header has no column '{}' (needs "
                          "target_mg,container_mg,seed)",
                          origin, line_no, name));
      header_fields = fields.size();
      continue;
    }
    auto field = [&](const char* name) -> std::pair<std::string, std::string> {
      const std::size_t i = column.at(name);
      const std::string where =
          fmt::format("suite {} line {} column {} ({})", origin, line_no, i + 1, name);
      if (i >= fields.size())
        throw UsageError(
            fmt::format("suite {} line {}: {} fields, the header has {}; column {} "
                        "({}) is missing",
                        origin, line_no, fields.size(), header_fields, i + 1, name));
      return {fields[i], where};
    };
    BenchRequest r;
    r.index = static_cast<int>(suite.size()) + 1;
    {
      auto [v, where] = field("target_mg");
      r.target_mg = parse_positive(v, where);
    }
    {
      auto [v, where] = field("container_mg");
      r.container_mg = parse_positive(v, where);
    }
    {
      auto [v, where] = field("seed");
      r.seed = parse_seed(v, where);
    }
    suite.push_back(r);
  }
  if (column.empty())
    throw UsageError(
        fmt::format("suite {}: empty (needs the header target_mg,container_mg,seed)", origin));
  if (suite.empty()) throw UsageError(fmt::format("suite {}: no request after the header", origin));
  return suite;
}

std::vector<BenchRequest> load_suite(const std::string& spec) {
  if (spec == "paper") return paper_suite();
  // NAME:N[:SEED] for the drawn suites.
  for (const char* name : {"random", "heldout", "tuning", "thin", "small"}) {
    const std::string prefix = std::string(name) + ":";
    if (spec.rfind(prefix, 0) != 0) continue;
    const std::string rest = spec.substr(prefix.size());
    const auto colon = rest.find(':');
    const std::string n_text = rest.substr(0, colon);
    const std::string seed_text = colon == std::string::npos ? "1" : rest.substr(colon + 1);
    int n = 0;
    const auto [p, ec] = std::from_chars(n_text.data(), n_text.data() + n_text.size(), n);
    if (n_text.empty() || ec != std::errc{} || p != n_text.data() + n_text.size())
      throw UsageError(fmt::format("--suite {}: expected {}:N{} with N a count", spec, name,
                                   prefix == "heldout:" ? "" : " or " + prefix + "N:SEED"));
    if (prefix == "heldout:") {
      if (colon != std::string::npos)
        throw UsageError("--suite " + spec + ": the held-out suite has one stream: heldout:N");
      return heldout_suite(n);
    }
    const std::uint64_t seed = parse_seed(seed_text, "--suite " + spec + " seed");
    if (prefix == "thin:") return thin_suite(n, seed);
    if (prefix == "small:") return small_suite(n, seed);
    return prefix == "random:" ? random_suite(n, seed) : tuning_suite(n, seed);
  }
  std::ifstream file(spec);
  if (!file)
    throw UsageError(
        fmt::format("--suite {}: cannot read the file (expected a CSV file, 'paper', 'random:N', "
                    "'heldout:N', 'tuning:N', 'thin:N' or 'small:N')",
                    spec));
  std::stringstream text;
  text << file.rdbuf();
  return parse_suite_csv(text.str(), spec);
}

std::string to_csv(const std::vector<BenchRequest>& suite) {
  std::string out = "target_mg,container_mg,seed\n";
  for (const auto& r : suite) out += fmt::format("{},{},{}\n", r.target_mg, r.container_mg, r.seed);
  return out;
}

}  // namespace granular::eval
