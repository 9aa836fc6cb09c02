#include <nlohmann/json.hpp>

#include "granular/supervisor/supervisor.hpp"

namespace granular::supervisor {

std::string to_json(const DispenseResult& r) {
  nlohmann::ordered_json j;
  j["target_mg"] = r.target_mg;
  j["dispensed_mg"] = r.dispensed_mg;
  j["true_dispensed_mg"] = r.true_dispensed_mg ? nlohmann::ordered_json(*r.true_dispensed_mg)
                                               : nlohmann::ordered_json(nullptr);
  j["error_mg"] = r.error_mg;
  j["within_tolerance"] = r.within_tolerance;
  j["tolerance_mg"] = r.tolerance_mg;
  j["case"] = to_string(r.dispense_case);
  j["strategy"] = to_string(r.strategy);
  j["t_o_s"] = r.t_o_s;
  j["t_p_s"] = r.t_p_s;
  j["t_s_s"] = r.t_s_s;
  j["t_d_s"] = r.t_d_s;
  j["t_t_s"] = r.t_t_s;
  j["scoops"] = r.scoops;
  j["pile_strokes"] = r.pile_strokes;
  j["bulk_pours"] = r.bulk_pours;
  j["shakes"] = r.shakes;
  j["undershoots"] = r.undershoots;
  j["portions"] = r.portions;
  j["source_mg"] = r.source_mg;
  j["transfer_check_mg"] = r.transfer_check_mg;
  j["dispense_id"] = r.dispense_id;
  j["message"] = r.message;
  return j.dump();
}

}  // namespace granular::supervisor
