#include "trial_columns.hpp"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <type_traits>

namespace granular::store::detail {

namespace {

enum class Side { input, outcome };
/// Whether a stored trial may lack the value (it then reads as the struct's default).
enum class Presence { required, may_be_absent };

// Each kind's fields, in one list per kind: f(side, name, member, presence), where member is
// a double or a std::optional<double> (absent when it has no value).
template <class F>
void fields(ScoopTrial& t, F&& f) {
  f(Side::input, "score", t.score, Presence::required);
  f(Side::input, "container_mg", t.container_mg, Presence::required);
  f(Side::input, "inscoop_before_mg", t.inscoop_before_mg, Presence::may_be_absent);
  f(Side::input, "swept_mg", t.swept_mg, Presence::may_be_absent);
  f(Side::input, "lip_height_mm", t.lip_height_mm, Presence::may_be_absent);
  f(Side::input, "path_in_material_mm", t.path_in_material_mm, Presence::may_be_absent);
  f(Side::outcome, "scooped_mg", t.scooped_mg, Presence::required);
}

template <class F>
void fields(StrokeTrial& t, F&& f) {
  f(Side::input, "score_before", t.score_before, Presence::required);
  f(Side::input, "container_mg", t.container_mg, Presence::required);
  f(Side::outcome, "score_after", t.score_after, Presence::required);
}

template <class F>
void fields(PourTrial& t, F&& f) {
  f(Side::input, "angle_deg", t.angle_deg, Presence::required);
  f(Side::input, "accel_factor", t.accel_factor, Presence::required);
  f(Side::input, "inscoop_mg", t.inscoop_mg, Presence::required);
  f(Side::input, "predicted_mg", t.predicted_mg, Presence::may_be_absent);
  f(Side::outcome, "poured_mg", t.poured_mg, Presence::required);
}

template <class F>
void fields(ShakeTrial& t, F&& f) {
  f(Side::input, "tilt_deg", t.tilt_deg, Presence::required);
  f(Side::input, "duty", t.duty, Presence::required);
  f(Side::input, "duration_ms", t.duration_ms, Presence::required);
  f(Side::input, "inscoop_mg", t.inscoop_mg, Presence::required);
  f(Side::outcome, "removed_mg", t.removed_mg, Presence::required);
}

template <class Member>
constexpr bool is_optional_v = std::is_same_v<Member, std::optional<double>>;

std::map<std::string, double> parse_column(const std::string& text, const char* column) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object())
    throw std::invalid_argument(fmt::format("{} is not a JSON object: {}", column, text));
  std::map<std::string, double> values;
  for (const auto& [key, value] : j.items()) {
    if (!value.is_number())
      throw std::invalid_argument(fmt::format("{}.{} is not a number", column, key));
    values[key] = value.get<double>();
  }
  return values;
}

template <class Trial>
Trial decode(TrialKind kind, const std::map<std::string, double>& inputs,
             const std::map<std::string, double>& outcome) {
  Trial t{};
  fields(t, [&](Side side, const char* name, auto& member, Presence presence) {
    const auto& values = side == Side::input ? inputs : outcome;
    const auto it = values.find(name);
    if (it == values.end()) {
      if (presence == Presence::required)
        throw std::invalid_argument(fmt::format("a {} trial lacks {}.{}", to_string(kind),
                                                side == Side::input ? "inputs" : "outcome", name));
      return;
    }
    member = it->second;
  });
  return t;
}

}  // namespace

NamedValues named_values(const TrialData& data) {
  NamedValues out;
  std::visit(
      [&](auto t) {  // a copy: fields() takes its members by reference
        fields(t, [&](Side side, const char* name, const auto& member, Presence) {
          auto& values = side == Side::input ? out.inputs : out.outcome;
          if constexpr (is_optional_v<std::decay_t<decltype(member)>>) {
            if (member) values[name] = *member;
          } else {
            values[name] = member;
          }
        });
      },
      data);
  return out;
}

std::string column_text(const std::map<std::string, double>& values) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, value] : values) {
    if (!std::isfinite(value))
      throw std::invalid_argument(fmt::format("trial value {} is not finite", key));
    j[key] = value;
  }
  return j.dump();
}

TrialData trial_data_from_columns(TrialKind kind, const std::string& inputs_text,
                                  const std::string& outcome_text) {
  const auto inputs = parse_column(inputs_text, "inputs");
  const auto outcome = parse_column(outcome_text, "outcome");
  switch (kind) {
    case TrialKind::scoop:
      return decode<ScoopTrial>(kind, inputs, outcome);
    case TrialKind::stroke:
      return decode<StrokeTrial>(kind, inputs, outcome);
    case TrialKind::pour:
      return decode<PourTrial>(kind, inputs, outcome);
    case TrialKind::shake:
      return decode<ShakeTrial>(kind, inputs, outcome);
  }
  throw std::invalid_argument("unknown trial kind");
}

}  // namespace granular::store::detail
