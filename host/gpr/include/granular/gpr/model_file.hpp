#pragma once
// Model files: a fitted model as versioned JSON (format "granular-gpr-model", version 1):
// kind, inputs, output, kernel, mean, noise model, hyperparameters, scaling, the fit report
// and the training trials. Loading rebuilds the factorisation from these (no refit).
#include <filesystem>

#include <nlohmann/json.hpp>

#include "granular/gpr/gp_model.hpp"

namespace granular::gpr {

inline constexpr int kModelFileVersion = 1;

nlohmann::json model_to_json(const GpModel& model);

/// Throws granular::UsageError naming the field when a field is missing or of the wrong
/// type, when the format or version differs from kModelFileVersion, or when the contents
/// are inconsistent (sizes, kind, names).
GpModel model_from_json(const nlohmann::json& json);

/// Writes atomically: a temporary file in the same folder, then rename. Throws
/// granular::UsageError if the folder cannot be written; the target is never half-written.
void save_model(const GpModel& model, const std::filesystem::path& path);

/// Reads and parses a model file; throws granular::UsageError naming the file on any error.
GpModel load_model(const std::filesystem::path& path);

}  // namespace granular::gpr
