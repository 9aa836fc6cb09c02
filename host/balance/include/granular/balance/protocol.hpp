#pragma once
// MT-SICS framing and responses (docs/reference/mt-sics.md), with no dependency beyond the
// standard library (the fuzz build compiles this file on its own).
//
// LineSplitter cuts a byte stream into lines at LF (a CR before it is dropped); a line longer
// than its bound is discarded whole and counted. parse_response() turns one line into a
// Response, or nullopt for anything that is not a well-formed MT-SICS answer: a garbled line
// is never turned into a mass.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace granular::balance {

/// Longest line accepted, without its CR LF. MT-SICS answers are well under 100 characters.
inline constexpr std::size_t kMaxLineLength = 256;

class LineSplitter {
 public:
  explicit LineSplitter(std::size_t max_line_length = kMaxLineLength)
      : max_line_length_(max_line_length) {}
  /// Appends bytes; complete lines become available from next_line().
  void feed(std::string_view bytes);
  /// The oldest complete line (without CR LF), or nullopt when none is complete.
  std::optional<std::string> next_line();
  /// Lines dropped because they exceeded the bound.
  [[nodiscard]] std::uint64_t overlong_lines() const { return overlong_; }
  /// Drops everything buffered (after a reconnect).
  void clear();

 private:
  std::size_t max_line_length_;
  std::string partial_;
  bool discarding_ = false;  ///< inside an overlong line, until its LF
  std::vector<std::string> lines_;
  std::size_t next_ = 0;
  std::uint64_t overlong_ = 0;
};

/// What a line says, by its command and status (the second token).
enum class ResponseKind {
  weight_stable,        ///< `S S <value> <unit>` (answer to S, SI, SIR)
  weight_dynamic,       ///< `S D <value> <unit>` (SI, SIR)
  weight_not_possible,  ///< `S I`: no stable value now (taring, no stability in time)
  overload,             ///< `S +`
  underload,            ///< `S -`
  syntax_error,         ///< `ES`: the balance did not know the command
  transmission_error,   ///< `ET`
  logical_error,        ///< `EL`: the command cannot be executed with these parameters
  done,                 ///< `<cmd> A [params]`: executed (Z A, TAC A, I2 A "...", I4 A "...")
  not_executable,       ///< `<cmd> I`: not executable now (Z I, T I, ...)
  over_range,           ///< `<cmd> +` (not S): e.g. Z +, T +
  under_range,          ///< `<cmd> -` (not S)
  tare_stable,          ///< `T S <value> <unit>`: tared, the tare weight
  other,                ///< a well-formed answer of another kind (e.g. `I0 B ...`, `L`)
};

struct Response {
  ResponseKind kind = ResponseKind::other;
  std::string command;             ///< first token: S, Z, T, I2, I4, ES, ...
  std::string status;              ///< second token (A, S, D, I, +, -, B, L); empty for E*
  std::optional<double> value;     ///< the number of a weight (in `unit`)
  std::string unit;                ///< the unit as sent (g, mg, kg, ...)
  std::vector<std::string> texts;  ///< quoted parameters, unquoted
};

/// Parses one line (without CR LF). nullopt when it is not a well-formed answer: empty,
/// control or non-ASCII bytes, an unknown status, a weight without a valid number, a number
/// with anything but digits, one point and a sign, an unterminated quote.
[[nodiscard]] std::optional<Response> parse_response(std::string_view line);

/// A value in `unit` converted to mg: g and mg only; nullopt for any other unit.
[[nodiscard]] std::optional<double> to_mg(double value, std::string_view unit);

/// A mass in mg as MT-SICS prints it in grams at 0.1 mg readability: right-aligned in 10
/// characters with four decimals ("    0.0123"), sign where negative.
[[nodiscard]] std::string format_grams(double mass_mg);

}  // namespace granular::balance
