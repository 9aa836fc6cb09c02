#pragma once
// The host's cell file for a running rig: what `granular status|dispense --cell hil.yaml`
// read to reach the rig exactly as they reach a real cell.
#include <filesystem>

#include "granular/rig/endpoints.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace granular::rig {

/// The rig's cell name: models and trials are kept per cell name and material, so a store
/// trained on a simulated cell of this name serves the rig.
inline constexpr const char* kRigCellName = "hil-rig";

/// The cell for the rig's endpoints: kind "hardware" (the host talks to devices, it runs no
/// simulation), CAN = the rig's bus URI and node, robot = 127.0.0.1 and the EGM port the
/// host must bind, camera = the rig's frame folder; geometry, material density and camera
/// calibration as the world process reported them; scooper and limits of the built-in cell.
/// Throws std::out_of_range when the endpoints lack a world fact.
[[nodiscard]] supervisor::CellConfig rig_cell_config(const RigEndpoints& e);

/// Writes rig_cell_config(e) to `path` in the cell file format (checked by parsing it back).
/// Throws std::runtime_error when it cannot be written.
void write_cell_file(const std::filesystem::path& path, const RigEndpoints& e);

}  // namespace granular::rig
