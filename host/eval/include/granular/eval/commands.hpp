#pragma once
// `granular bench`, `granular sweep-baseline` and `granular results` (host/eval/README.md):
// bench runs each request on a fresh in-process simulated cell with each strategy, every
// strategy in its own lane, and prints the per-request rows and the per-strategy summary (or
// one JSON object with --json); --out DIR also writes DIR/report.html (figures),
// DIR/bench.json and DIR/suite.csv. sweep-baseline chooses the baseline's pile threshold;
// results regenerates the docs' tables from docs/results/.
// Bad input throws granular::UsageError (exit 2); a cell fault granular::CellFault (exit 1).

#include "granular/supervisor/session.hpp"

#include "granular/common/cli_fwd.hpp"

namespace granular::eval {

/// Registers `bench`, `sweep-baseline` and `results` on `app`; `backends` supplies the simulated
/// cell and the models.
void add_eval_commands(CLI::App& app, supervisor::CellBackends backends);

}  // namespace granular::eval
