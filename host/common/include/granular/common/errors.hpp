#pragma once
// Error types shared by the host libraries and the CLI.
#include <stdexcept>
#include <string>

namespace granular {

/// Bad input from a user: arguments, files, values. The CLI prints the message and exits 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A fault of the cell or of a component at run time (a timeout, a refused command, a bus
/// fault). The CLI prints the message and exits 1.
class CellFault : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace granular
