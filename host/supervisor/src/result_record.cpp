#include "granular/supervisor/supervisor.hpp"

namespace granular::supervisor {

store::DispenseRecord to_dispense_record(const DispenseResult& r, const std::string& cell,
                                         const std::string& material, store::DispenseState state) {
  store::DispenseRecord record;
  record.id = r.dispense_id;
  record.cell = cell;
  record.material = material;
  record.strategy = to_string(r.strategy);
  record.target_mg = r.target_mg;
  record.tolerance_mg = r.tolerance_mg;
  record.state = state;
  record.case_kind = to_string(r.dispense_case);
  record.source_mg = r.source_mg;
  record.dispensed_mg = r.dispensed_mg;
  record.true_dispensed_mg = r.true_dispensed_mg;
  record.error_mg = r.error_mg;
  record.within_tolerance = r.within_tolerance;
  record.t_p_s = r.t_p_s;
  record.t_s_s = r.t_s_s;
  record.t_d_s = r.t_d_s;
  record.t_t_s = r.t_t_s;
  record.t_o_s = r.t_o_s;
  record.scoops = r.scoops;
  record.pile_strokes = r.pile_strokes;
  record.bulk_pours = r.bulk_pours;
  record.shakes = r.shakes;
  record.message = r.message;
  return record;
}

}  // namespace granular::supervisor
