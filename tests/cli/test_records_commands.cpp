// `granular records verify | list | export` on stores with good and edited records.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "common/cli_runner.hpp"
#include "common/scratch.hpp"
#include "granular/cli/records_commands.hpp"
#include "granular/common/errors.hpp"
#include "granular/store/store.hpp"
#include "sqlite3.h"

namespace gs = granular::store;
namespace fs = std::filesystem;
using granular::testing::run_cli;

namespace {

std::string records(const std::vector<std::string>& args) {
  return run_cli([](CLI::App& app) { granular::cli::add_records_commands(app); }, args);
}

fs::path store_with_doses(const std::string& name, int n) {
  const fs::path p = granular::testing::scratch_file(name);
  gs::TrialStore store(p);
  for (int i = 0; i < n; ++i) {
    gs::Job j;
    j.sample_id = "V" + std::to_string(i);
    j.target_mg = 40 + i;
    j.tolerance_mg = 1;
    j.strategy = "gpr";
    store.add_job(j);
    j = *store.claim_next_job();
    j.state = gs::JobState::done;
    gs::DosingRecord r;
    r.sample_id = j.sample_id;
    r.target_mg = j.target_mg;
    r.tolerance_mg = 1;
    r.dispensed_mg = j.target_mg + 0.1;
    r.within_tolerance = true;
    r.material = "silica";
    r.strategy = "gpr";
    store.finish_job(j, r);
  }
  return p;
}

void raw_sql(const fs::path& p, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(p.string().c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(db);
}

}  // namespace

TEST(RecordsCommands, VerifyPassesAnIntactChainAndNamesTheFirstEditedRecord) {
  const fs::path p = store_with_doses("verify.sqlite", 3);
  EXPECT_NE(records({"records", "verify", "--store", p.string()}).find("3 dosing record(s)"),
            std::string::npos);
  raw_sql(p,
          "DROP TRIGGER dosing_records_no_update; UPDATE dosing_records SET target_mg=41.5 "
          "WHERE id=2");
  try {
    records({"records", "verify", "--store", p.string()});
    FAIL() << "an edited record verified";
  } catch (const granular::CellFault& e) {
    EXPECT_NE(std::string(e.what()).find("first bad record 2"), std::string::npos) << e.what();
  }
}

TEST(RecordsCommands, MissingStoreAndBadSinceAreUsageErrors) {
  const fs::path missing = granular::testing::scratch_file("none.sqlite");
  EXPECT_THROW(records({"records", "verify", "--store", missing.string()}), granular::UsageError);
  EXPECT_FALSE(fs::exists(missing));
  const fs::path p = store_with_doses("since.sqlite", 1);
  EXPECT_THROW(records({"records", "list", "--store", p.string(), "--since", "yesterday"}),
               granular::UsageError);
  EXPECT_THROW(records({"records", "export", "--store", p.string()}), granular::UsageError);
}

TEST(RecordsCommands, ListAsJsonAndExportCsvToAFile) {
  const fs::path p = store_with_doses("list.sqlite", 2);
  const auto array = nlohmann::json::parse(
      records({"records", "list", "--store", p.string(), "--json", "--sample-id", "V1"}));
  ASSERT_EQ(array.size(), 1u);
  EXPECT_EQ(array[0]["sample_id"], "V1");
  EXPECT_EQ(array[0]["sha256"].get<std::string>().size(), 64u);
  const fs::path out = granular::testing::scratch_file("records.csv");
  records({"records", "export", "--csv", "--store", p.string(), "--out", out.string()});
  std::ifstream in(out);
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) ++lines;
  EXPECT_EQ(lines, 3);
  EXPECT_FALSE(fs::exists(out.string() + ".partial"));
}
