#pragma once
// `granular bench`:
//   granular bench --suite FILE.csv|paper|random:N[:SEED] [--strategy gpr,baseline,oracle]
//                  [--material NAME|FILE] [--seeds N] [--json] [--out DIR]
//                  [--cell FILE] [--store FILE] [--train-trials N]
// Runs each request on a fresh in-process simulated cell with each strategy and prints the
// per-request rows and the per-strategy summary (or one JSON object with --json); --out DIR
// also writes DIR/report.html (figures), DIR/bench.json and DIR/suite.csv.
// Bad input throws granular::UsageError (exit 2); a cell fault granular::CellFault (exit 1).
#include <CLI/CLI.hpp>

#include "granular/supervisor/session.hpp"

namespace granular::eval {

/// Registers `bench` on `app`; `backends` supplies the simulated cell and the models.
void add_eval_commands(CLI::App& app, supervisor::CellBackends backends);

}  // namespace granular::eval
