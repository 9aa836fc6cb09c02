#include "granular/balance/protocol.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace granular::balance {

void LineSplitter::feed(std::string_view bytes) {
  for (const char c : bytes) {
    if (c == '\n') {
      if (discarding_) {
        discarding_ = false;
      } else {
        if (!partial_.empty() && partial_.back() == '\r') partial_.pop_back();
        lines_.push_back(std::move(partial_));
      }
      partial_.clear();
      continue;
    }
    if (discarding_) continue;
    partial_.push_back(c);
    // One more than the bound for the CR that may still come before the LF.
    if (partial_.size() > max_line_length_ + 1) {
      partial_.clear();
      discarding_ = true;
      ++overlong_;
    }
  }
}

std::optional<std::string> LineSplitter::next_line() {
  if (next_ >= lines_.size()) {
    lines_.clear();
    next_ = 0;
    return std::nullopt;
  }
  std::string line = std::move(lines_[next_++]);
  if (next_ == lines_.size()) {
    lines_.clear();
    next_ = 0;
  }
  return line;
}

void LineSplitter::clear() {
  partial_.clear();
  discarding_ = false;
  lines_.clear();
  next_ = 0;
}

namespace {

bool upper_or_digit(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9');
}

/// A decimal number: optional sign, digits with at most one point, at least one digit.
std::optional<double> parse_number(std::string_view s) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '-' || s[i] == '+')) ++i;
  int digits = 0, points = 0;
  for (std::size_t j = i; j < s.size(); ++j) {
    if (s[j] >= '0' && s[j] <= '9') {
      ++digits;
    } else if (s[j] == '.') {
      ++points;
    } else {
      return std::nullopt;
    }
  }
  if (digits == 0 || points > 1 || digits > 15) return std::nullopt;
  const std::string copy(s);
  char* end = nullptr;
  const double v = std::strtod(copy.c_str(), &end);
  if (end != copy.c_str() + copy.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

bool valid_unit(std::string_view u) {
  if (u.empty() || u.size() > 8) return false;
  for (const char c : u)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '%' || c == '/')) return false;
  return true;
}

/// Splits at runs of spaces; a double-quoted token keeps its spaces. false on an unterminated
/// quote or a quote inside a bare token.
bool tokenize(std::string_view line, std::vector<std::string>& tokens, std::vector<bool>& quoted) {
  std::size_t i = 0;
  while (i < line.size()) {
    if (line[i] == ' ') {
      ++i;
      continue;
    }
    if (line[i] == '"') {
      const std::size_t close = line.find('"', i + 1);
      if (close == std::string_view::npos) return false;
      if (close + 1 < line.size() && line[close + 1] != ' ') return false;
      tokens.emplace_back(line.substr(i + 1, close - i - 1));
      quoted.push_back(true);
      i = close + 1;
      continue;
    }
    std::size_t j = i;
    while (j < line.size() && line[j] != ' ') {
      if (line[j] == '"') return false;
      ++j;
    }
    tokens.emplace_back(line.substr(i, j - i));
    quoted.push_back(false);
    i = j;
  }
  return true;
}

}  // namespace

std::optional<Response> parse_response(std::string_view line) {
  if (line.empty() || line.size() > kMaxLineLength) return std::nullopt;
  for (const char c : line) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u > 0x7e) return std::nullopt;
  }
  std::vector<std::string> tokens;
  std::vector<bool> quoted;
  if (!tokenize(line, tokens, quoted) || tokens.empty() || quoted[0]) return std::nullopt;

  Response r;
  r.command = tokens[0];
  if (r.command.size() > 8) return std::nullopt;
  for (const char c : r.command)
    if (!upper_or_digit(c)) return std::nullopt;

  if (r.command == "ES" || r.command == "ET" || r.command == "EL") {
    if (tokens.size() != 1) return std::nullopt;
    r.kind = r.command == "ES"   ? ResponseKind::syntax_error
             : r.command == "ET" ? ResponseKind::transmission_error
                                 : ResponseKind::logical_error;
    return r;
  }
  if (tokens.size() < 2 || quoted[1]) return std::nullopt;
  r.status = tokens[1];
  const std::size_t rest = tokens.size() - 2;

  auto weight = [&](ResponseKind kind) -> std::optional<Response> {
    if (rest != 2 || quoted[2] || quoted[3]) return std::nullopt;
    r.value = parse_number(tokens[2]);
    if (!r.value || !valid_unit(tokens[3])) return std::nullopt;
    r.unit = tokens[3];
    r.kind = kind;
    return r;
  };
  auto bare = [&](ResponseKind kind) -> std::optional<Response> {
    if (rest != 0) return std::nullopt;
    r.kind = kind;
    return r;
  };

  if (r.command == "S") {
    if (r.status == "S") return weight(ResponseKind::weight_stable);
    if (r.status == "D") return weight(ResponseKind::weight_dynamic);
    if (r.status == "I") return bare(ResponseKind::weight_not_possible);
    if (r.status == "+") return bare(ResponseKind::overload);
    if (r.status == "-") return bare(ResponseKind::underload);
    return std::nullopt;
  }
  if (r.command == "T" && r.status == "S") return weight(ResponseKind::tare_stable);
  if (r.status == "I") return bare(ResponseKind::not_executable);
  if (r.status == "+") return bare(ResponseKind::over_range);
  if (r.status == "-") return bare(ResponseKind::under_range);
  if (r.status == "A" || r.status == "B") {
    // Parameters: quoted texts, or bare values (e.g. TA A 0.0000 g).
    for (std::size_t i = 2; i < tokens.size(); ++i) {
      if (quoted[i]) r.texts.push_back(tokens[i]);
    }
    if (rest == 2 && !quoted[2] && !quoted[3]) {
      r.value = parse_number(tokens[2]);
      if (r.value && valid_unit(tokens[3])) r.unit = tokens[3];
    }
    r.kind = r.status == "A" ? ResponseKind::done : ResponseKind::other;
    return r;
  }
  if (r.status == "L") return bare(ResponseKind::other);
  return std::nullopt;
}

std::optional<double> to_mg(double value, std::string_view unit) {
  if (unit == "g") return value * 1000.0;
  if (unit == "mg") return value;
  return std::nullopt;
}

std::string format_grams(double mass_mg) {
  // Rounded to the readability (0.1 mg) first, so that -0.00004 g prints as 0.0000.
  double tenths = std::round(mass_mg * 10.0);
  if (tenths == 0.0) tenths = 0.0;  // no "-0.0000"
  char buf[32];
  std::snprintf(buf, sizeof buf, "%10.4f", tenths / 10000.0);
  return buf;
}

}  // namespace granular::balance
