// CSV export of the store's tables (RFC 4180 quoting where a field needs it).
#include <fmt/format.h>

#include <ostream>
#include <set>

#include "granular/store/store.hpp"
#include "trial_columns.hpp"

namespace granular::store {

namespace {

std::string quoted(const std::string& field) {
  if (field.find_first_of(",\"\n\r") == std::string::npos) return field;
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string number(double value) {
  return fmt::format("{}", value);
}

}  // namespace

void TrialStore::export_trials_csv(std::ostream& out) const {
  const std::vector<TrialRecord> all = all_trials();
  std::vector<detail::NamedValues> values;
  std::set<std::string> input_names, outcome_names;
  for (const TrialRecord& t : all) {
    values.push_back(detail::named_values(t.data));
    for (const auto& [k, v] : values.back().inputs) input_names.insert(k);
    for (const auto& [k, v] : values.back().outcome) outcome_names.insert(k);
  }
  out << "id,dispense_id,kind,cell,material,training,started_s,duration_s";
  for (const std::string& n : input_names) out << ',' << quoted("in_" + n);
  for (const std::string& n : outcome_names) out << ',' << quoted("out_" + n);
  out << '\n';
  for (std::size_t i = 0; i < all.size(); ++i) {
    const TrialRecord& t = all[i];
    const detail::NamedValues& v = values[i];
    out << t.id << ',' << (t.dispense_id ? std::to_string(*t.dispense_id) : "") << ','
        << to_string(t.kind()) << ',' << quoted(t.cell) << ',' << quoted(t.material) << ','
        << (t.training ? 1 : 0) << ',' << number(t.started_s) << ',' << number(t.duration_s);
    for (const std::string& n : input_names) {
      auto it = v.inputs.find(n);
      out << ',' << (it == v.inputs.end() ? "" : number(it->second));
    }
    for (const std::string& n : outcome_names) {
      auto it = v.outcome.find(n);
      out << ',' << (it == v.outcome.end() ? "" : number(it->second));
    }
    out << '\n';
  }
}

void TrialStore::export_dispenses_csv(std::ostream& out) const {
  out << "id,cell,material,strategy,target_mg,tolerance_mg,state,started_utc,finished_utc,"
         "case,source_mg,dispensed_mg,true_dispensed_mg,error_mg,within_tolerance,t_p_s,t_s_s,"
         "t_d_s,t_t_s,t_o_s,scoops,pile_strokes,bulk_pours,shakes,message\n";
  for (const DispenseRecord& d : dispenses()) {
    out << d.id << ',' << quoted(d.cell) << ',' << quoted(d.material) << ',' << quoted(d.strategy)
        << ',' << number(d.target_mg) << ',' << number(d.tolerance_mg) << ',' << to_string(d.state)
        << ',' << d.started_utc << ',' << d.finished_utc << ',' << d.case_kind << ','
        << number(d.source_mg) << ',' << number(d.dispensed_mg) << ','
        << (d.true_dispensed_mg ? number(*d.true_dispensed_mg) : "") << ',' << number(d.error_mg)
        << ',' << (d.within_tolerance ? 1 : 0) << ',' << number(d.t_p_s) << ',' << number(d.t_s_s)
        << ',' << number(d.t_d_s) << ',' << number(d.t_t_s) << ',' << number(d.t_o_s) << ','
        << d.scoops << ',' << d.pile_strokes << ',' << d.bulk_pours << ',' << d.shakes << ','
        << quoted(d.message) << '\n';
  }
}

void TrialStore::export_records_csv(std::ostream& out, const RecordsFilter& filter) const {
  out << "id,job_id,sample_id,operator,lot,material,target_mg,tolerance_mg,target_position,"
         "dispensed_mg,within_tolerance,outcome,started_at,ended_at,strategy,balance_identity,"
         "balance_calibration_date,software_version,prev_sha256,sha256\n";
  for (const DosingRecord& r : dosing_records(filter)) {
    out << r.id << ',' << r.job_id << ',' << quoted(r.sample_id) << ',' << quoted(r.operator_name)
        << ',' << quoted(r.lot) << ',' << quoted(r.material) << ',' << number(r.target_mg) << ','
        << number(r.tolerance_mg) << ',' << r.target_position << ','
        << (r.dispensed_mg ? number(*r.dispensed_mg) : "") << ',' << (r.within_tolerance ? 1 : 0)
        << ',' << r.outcome << ',' << r.started_at << ',' << r.ended_at << ',' << quoted(r.strategy)
        << ',' << quoted(r.balance_identity) << ',' << quoted(r.balance_calibration_date) << ','
        << quoted(r.software_version) << ',' << r.prev_sha256 << ',' << r.sha256 << '\n';
  }
}

}  // namespace granular::store
