#pragma once
// The one place that maps a trial's typed inputs and outcome (records.hpp) to the store's
// `inputs` and `outcome` columns and back. Each column holds a JSON object of named values
// whose names carry their unit (the layout of schema 1, kept so existing stores load):
//   scoop:  inputs {score, container_mg, inscoop_before_mg}         outcome {scooped_mg}
//   stroke: inputs {score_before, container_mg}                     outcome {score_after}
//   pour:   inputs {angle_deg, accel_factor, inscoop_mg[, predicted_mg]}  outcome {poured_mg}
//   shake:  inputs {tilt_deg, duty, duration_ms, inscoop_mg}        outcome {removed_mg}
#include <map>
#include <string>

#include "granular/store/records.hpp"

namespace granular::store::detail {

/// A trial's inputs and outcome by name, as the columns hold them.
struct NamedValues {
  std::map<std::string, double> inputs;
  std::map<std::string, double> outcome;
};

/// The named values of `data` (an absent optional value is left out).
[[nodiscard]] NamedValues named_values(const TrialData& data);

/// The column text (a JSON object) of `values`. Throws std::invalid_argument naming a value
/// that is not finite.
[[nodiscard]] std::string column_text(const std::map<std::string, double>& values);

/// The typed inputs and outcome of a trial of `kind` from its column texts. Names the kind
/// does not have are ignored; `inscoop_before_mg` may be absent (0: stores written before it
/// existed), `predicted_mg` may be absent (none). Throws std::invalid_argument if a text is
/// not a JSON object of numbers or another name of the kind is missing (the message names
/// it).
[[nodiscard]] TrialData trial_data_from_columns(TrialKind kind, const std::string& inputs,
                                                const std::string& outcome);

}  // namespace granular::store::detail
