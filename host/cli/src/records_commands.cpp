#include "granular/cli/records_commands.hpp"

#include <CLI/CLI.hpp>

#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <regex>
#include <string>

#include "granular/common/errors.hpp"
#include "granular/store/store.hpp"

namespace granular::cli {

namespace {

struct RecordsOptions {
  std::string store_file;
  std::string since;
  std::string sample_id;
  bool json = false;
  bool csv = false;
  std::string out_file;
};

/// Opens an existing store (a records command never creates one).
store::TrialStore open_existing(const RecordsOptions& o) {
  const std::filesystem::path path =
      o.store_file.empty() ? store::default_store_path() : std::filesystem::path(o.store_file);
  if (!std::filesystem::exists(path))
    throw UsageError("store " + path.string() + " does not exist");
  return store::TrialStore(path);
}

store::RecordsFilter filter_of(const RecordsOptions& o) {
  static const std::regex iso(R"(\d{4}-\d{2}-\d{2}(T\d{2}:\d{2}(:\d{2})?Z?)?)");
  if (!o.since.empty() && !std::regex_match(o.since, iso))
    throw UsageError("--since " + o.since +
                     ": expected an ISO 8601 UTC time, YYYY-MM-DD[THH:MM:SSZ]");
  return store::RecordsFilter{o.since, o.sample_id};
}

void run_verify(const RecordsOptions& o) {
  const store::TrialStore st = open_existing(o);
  const store::RecordsVerification v = st.verify_records();
  if (!v.ok())
    throw CellFault(fmt::format("the dosing records of {} do not verify: first bad record {}: {}",
                                st.path().string(), *v.first_bad_id, v.problem));
  std::printf("%zu dosing record(s) of %s verified: every hash and link holds\n", v.records,
              st.path().string().c_str());
}

void run_list(const RecordsOptions& o) {
  const store::TrialStore st = open_existing(o);
  const auto records = st.dosing_records(filter_of(o));
  if (o.json) {
    std::string text = "[";
    for (std::size_t i = 0; i < records.size(); ++i)
      text += (i ? "," : "") + store::dosing_record_json(records[i]);
    std::printf("%s]\n", text.c_str());
    return;
  }
  std::printf("%5s  %-20s %9s %12s  %-6s %-11s %s\n", "id", "sample", "target", "dispensed",
              "within", "outcome", "ended (UTC)");
  for (const auto& r : records)
    std::printf("%5lld  %-20s %6.1f mg %9s mg  %-6s %-11s %s\n", static_cast<long long>(r.id),
                r.sample_id.c_str(), r.target_mg,
                r.dispensed_mg ? fmt::format("{:.2f}", *r.dispensed_mg).c_str() : "-",
                r.within_tolerance ? "yes" : "no", r.outcome.c_str(), r.ended_at.c_str());
}

void run_export(const RecordsOptions& o) {
  if (!o.csv) throw UsageError("records export: only --csv is supported; pass --csv");
  const store::TrialStore st = open_existing(o);
  const store::RecordsFilter filter = filter_of(o);
  if (o.out_file.empty()) {
    st.export_records_csv(std::cout, filter);
    return;
  }
  // Atomic: the file appears whole or not at all.
  const std::filesystem::path out(o.out_file);
  const std::filesystem::path partial = out.string() + ".partial";
  {
    std::ofstream file(partial);
    if (!file) throw UsageError("cannot write " + o.out_file);
    st.export_records_csv(file, filter);
    file.flush();
    if (!file) throw UsageError("cannot write " + o.out_file);
  }
  std::filesystem::rename(partial, out);
}

void add_filter_options(CLI::App* cmd, RecordsOptions& o) {
  cmd->add_option("--since", o.since,
                  "Only records that ended at or after this ISO 8601 UTC time (YYYY-MM-DD or "
                  "YYYY-MM-DDTHH:MM:SSZ)");
  cmd->add_option("--sample-id", o.sample_id, "Only the records of this sample");
}

}  // namespace

void add_records_commands(CLI::App& app) {
  CLI::App* records = app.add_subcommand(
      "records", "The dosing records: one per dose, append-only and chained by SHA-256");
  records->require_subcommand(1);
  const std::string store_help =
      "Store (SQLite); default: $GRANULAR_STORE or ~/.local/share/granular/store.sqlite";
  {
    auto o = std::make_shared<RecordsOptions>();
    CLI::App* cmd = records->add_subcommand(
        "verify", "Check every record's hash and the chain; exit 1 naming the first bad record");
    cmd->add_option("--store", o->store_file, store_help);
    cmd->callback([o] { run_verify(*o); });
  }
  {
    auto o = std::make_shared<RecordsOptions>();
    CLI::App* cmd = records->add_subcommand("list", "Print the records, oldest first");
    cmd->add_option("--store", o->store_file, store_help);
    add_filter_options(cmd, *o);
    cmd->add_flag("--json", o->json, "Print a JSON array of the records");
    cmd->callback([o] { run_list(*o); });
  }
  {
    auto o = std::make_shared<RecordsOptions>();
    CLI::App* cmd = records->add_subcommand("export", "Export the records");
    cmd->add_option("--store", o->store_file, store_help);
    add_filter_options(cmd, *o);
    cmd->add_flag("--csv", o->csv, "As CSV (header and one row per record)");
    cmd->add_option("--out", o->out_file, "Write to this file (atomically) instead of stdout");
    cmd->callback([o] { run_export(*o); });
  }
}

}  // namespace granular::cli
