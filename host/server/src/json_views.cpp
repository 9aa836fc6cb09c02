#include "json_views.hpp"

namespace granular::server::detail {

namespace {
template <class T>
nlohmann::json or_null(const std::optional<T>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json();
}
nlohmann::json text_or_null(const std::string& s) {
  return s.empty() ? nlohmann::json() : nlohmann::json(s);
}
}  // namespace

nlohmann::json job_json(const store::Job& j) {
  return {
      {"id", j.id},
      {"sample_id", j.sample_id},
      {"target_mg", j.target_mg},
      {"tolerance_mg", j.tolerance_mg},
      {"target_position", j.target_position},
      {"operator", j.operator_name},
      {"lot", j.lot},
      {"strategy", j.strategy},
      {"state", store::to_string(j.state)},
      {"created_at", j.created_at},
      {"started_at", text_or_null(j.started_at)},
      {"ended_at", text_or_null(j.ended_at)},
      {"dispense_id", or_null(j.dispense_id)},
      {"record_id", or_null(j.record_id)},
      {"dispensed_mg", or_null(j.dispensed_mg)},
      {"true_dispensed_mg", or_null(j.true_dispensed_mg)},
      {"within_tolerance", j.within_tolerance},
      {"cell_duration_s", j.cell_duration_s},
      {"message", j.message},
  };
}

}  // namespace granular::server::detail
