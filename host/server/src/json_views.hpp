#pragma once
// The API's JSON views of the store's jobs (internal to the server; the dosing records'
// JSON is the store's own, dosing_record_json, so that what is served is what is hashed).
#include <nlohmann/json.hpp>

#include "granular/store/dosing.hpp"

namespace granular::server::detail {

/// A job as the API shows it: the request, its state and times (null until set), the
/// outcome (null until known).
[[nodiscard]] nlohmann::json job_json(const store::Job& job);

}  // namespace granular::server::detail
