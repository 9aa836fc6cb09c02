#include "granular/gpr/csv.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <string>

#include "granular/common/errors.hpp"

namespace granular::gpr {

namespace {
std::string trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return std::string(s.substr(b, e - b + 1));
}
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    out.push_back(trim(std::string_view(line).substr(
        start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}
}  // namespace

std::vector<Trial> read_trials_csv(std::istream& in, const ModelSpec& spec,
                                   std::string_view source) {
  const std::string src(source);
  std::string line;
  std::size_t line_no = 0;
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_no;
    if (!trim(line).empty()) {
      header = split(line);
      break;
    }
  }
  if (header.empty()) throw UsageError(src + ": empty file (expected a header line)");
  std::vector<std::string> wanted = spec.input_names;
  wanted.push_back(spec.output_name);
  std::vector<std::size_t> column;
  for (const auto& name : wanted) {
    std::size_t found = header.size();
    for (std::size_t c = 0; c < header.size(); ++c) {
      if (header[c] == name) found = c;
    }
    if (found == header.size()) throw UsageError(src + ": missing column '" + name + "'");
    column.push_back(found);
  }
  std::vector<Trial> trials;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const auto fields = split(line);
    Trial t;
    for (std::size_t w = 0; w < wanted.size(); ++w) {
      const std::string where =
          src + " line " + std::to_string(line_no) + ": column '" + wanted[w] + "'";
      if (column[w] >= fields.size()) throw UsageError(where + ": missing value");
      const std::string& f = fields[column[w]];
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
      if (f.empty() || ec != std::errc() || ptr != f.data() + f.size() || !std::isfinite(v)) {
        throw UsageError(where + ": '" + f + "' is not a number");
      }
      if (w < spec.input_count()) {
        t.inputs.push_back(v);
      } else {
        t.outcome_mg = v;
      }
    }
    trials.push_back(std::move(t));
  }
  if (trials.empty()) throw UsageError(src + ": no data rows");
  return trials;
}

std::vector<Trial> read_trials_csv(const std::filesystem::path& path, const ModelSpec& spec) {
  std::ifstream in(path);
  if (!in) throw UsageError("cannot read " + path.string());
  return read_trials_csv(in, spec, path.string());
}

}  // namespace granular::gpr
