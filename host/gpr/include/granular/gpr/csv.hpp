#pragma once
// Trials from CSV: a header line naming columns; the model's input and output columns are
// used by name, other columns ignored. Blank lines are skipped; CR LF is accepted.
#include <filesystem>
#include <istream>
#include <string_view>
#include <vector>

#include "granular/gpr/training_data.hpp"

namespace granular::gpr {

/// Throws granular::UsageError: "<source>: missing column 'accel'", "<source> line 7: column
/// 'score': 'abc' is not a number", a row with too few fields, or no data rows.
std::vector<Trial> read_trials_csv(std::istream& in, const ModelSpec& spec,
                                   std::string_view source);
std::vector<Trial> read_trials_csv(const std::filesystem::path& path, const ModelSpec& spec);

}  // namespace granular::gpr
