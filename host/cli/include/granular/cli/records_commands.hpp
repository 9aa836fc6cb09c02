#pragma once
// The dosing records' commands (the store's append-only, hash-chained records of every dose):
//   granular records verify [--store FILE]
//   granular records list [--store FILE] [--since TIME] [--sample-id ID] [--json]
//   granular records export --csv [--store FILE] [--since TIME] [--sample-id ID] [--out FILE]
// `verify` re-computes every record's SHA-256 and the chain; a record that does not hold is a
// CellFault naming it (exit 1). A store that does not exist is a UsageError (exit 2).

#include "granular/common/cli_fwd.hpp"

namespace granular::cli {

/// Registers `granular records` on `app`.
void add_records_commands(CLI::App& app);

}  // namespace granular::cli
