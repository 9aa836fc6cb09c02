#pragma once
// `granular serve [--cell FILE] [--listen HOST:PORT] [--store FILE] [--token-file FILE]
//                 [--container MG] [--material NAME|FILE] [--seed N]`
// runs the dosing server (server.hpp) until SIGINT or SIGTERM.

#include <string>

#include "granular/supervisor/session.hpp"

#include "granular/common/cli_fwd.hpp"

namespace granular::server {

/// Registers `granular serve` on `app`; `software_version` goes into every dosing record.
void add_serve_command(CLI::App& app, supervisor::CellBackends backends,
                       std::string software_version);

}  // namespace granular::server
