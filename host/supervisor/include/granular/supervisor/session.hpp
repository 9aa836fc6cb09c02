#pragma once
// A connection to a cell (simulated in-process, the HIL rig, or a real cell), the models
// fitted from the store, and how the CLI obtains both. The CLI's composition root
// (host/cli/src/main.cpp) supplies the backends: hil/cell the simulated one, host/supervisor
// the hardware one, host/gpr-backed models.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "granular/common/clock.hpp"
#include "granular/store/store.hpp"
#include "granular/supervisor/cell_config.hpp"
#include "granular/supervisor/ports.hpp"

namespace granular::supervisor {

/// What an operator's live view shows of a cell at one instant (what its devices last
/// reported, read without waiting); a part the cell cannot tell is empty.
struct CellSnapshot {
  std::optional<double> scale_mg;                   ///< the scale's latest (filtered) reading
  std::optional<std::array<double, 6>> joints_deg;  ///< the robot's latest joint feedback
};

/// The balance that weighs the source, for the dosing records.
struct BalanceInfo {
  std::string identity;          ///< maker, model, serial or the board's identity
  std::string calibration_date;  ///< ISO 8601 date of its last calibration; empty if unknown
};

class CellSession {
 public:
  virtual ~CellSession() = default;
  /// The clock everything of this cell runs on (virtual for the in-process cell).
  virtual Clock& clock() = 0;
  /// The cell's configuration as in force (the simulated cell fills in the material preset).
  [[nodiscard]] virtual const CellConfig& config() const = 0;
  /// Scale, robot and perception (and the truth probe on the simulated cell). Valid while
  /// the session lives. The models are not part of a session.
  virtual CellPorts ports() = 0;
  /// The evaluation's referee: the world's truth, read only around a dispense to score it
  /// (dispense_refereed), never handed to a decision. The simulated cell's world; null (the
  /// default) on a real cell.
  virtual TruthProbe* referee() { return nullptr; }
  /// Status lines for `granular status`: connection, firmware and protocol version, scale
  /// reading, robot state. Throws CellFault if the cell does not answer.
  virtual std::vector<std::pair<std::string, std::string>> status() = 0;
  /// The latest scale reading and joints, without waiting (on the thread that owns the
  /// cell, e.g. from an activity on its clock). The default knows nothing.
  virtual CellSnapshot snapshot() { return {}; }
  /// The balance's identity and calibration date. The default names none.
  virtual BalanceInfo balance_info() { return {"unknown balance", ""}; }
  /// The number of target positions (the cell file's rack; 1 without one).
  [[nodiscard]] virtual int target_positions() const { return 1; }
  /// Makes the next transfers empty the scoop into target `position` (0-based). Throws
  /// granular::UsageError for a position the cell does not have.
  virtual void select_target(int position);
};

/// Options of the simulated cell (the CLI's --container, --material, --seed).
struct SimulatedCellOptions {
  double container_mg = 2000.0;  ///< material in the source container at the start
  std::string material;          ///< preset name or YAML file; empty: the cell file's material
  std::uint64_t seed = 1;
  /// World mismatch names (see CellBackends::mismatches); empty: none.
  std::vector<std::string> mismatches;
  /// Simulated seconds per real second at most (0: as fast as the machine computes); for a
  /// simulated cell a person watches, as on the dosing server's operator page.
  double pace = 0;
};

/// A way the simulated world can depart from what the host assumes about it.
struct MismatchInfo {
  std::string name;
  std::string description;
};

/// A stored scoop trial's inputs as the scoop model takes them (seen inputs when the trial
/// has all three; trials stored before they were recorded have none).
[[nodiscard]] inline ScoopView scoop_view_of(const store::ScoopTrial& t) {
  ScoopView v{t.score, t.container_mg, std::nullopt};
  if (t.swept_mg && t.lip_height_mm && t.path_in_material_mm)
    v.seen = SeenInputs{*t.swept_mg, *t.lip_height_mm, *t.path_in_material_mm};
  return v;
}

/// A scoop trial with the seen inputs of `seen` (none: left absent).
[[nodiscard]] inline store::ScoopTrial with_seen(store::ScoopTrial t,
                                                 const std::optional<SeenInputs>& seen) {
  if (seen) {
    t.swept_mg = seen->swept_mg;
    t.lip_height_mm = seen->lip_height_mm;
    t.path_in_material_mm = seen->path_in_material_mm;
  }
  return t;
}

/// The scoop and pour models of one cell and material.
/// What a model set's fits took from other materials (`granular train --transfer`): per
/// model "transferred from A (100 trials), B (40 trials)", or why not; empty for a plain fit.
struct TransferInfo {
  std::string scoop, pour;
  std::string sources;  ///< the sources of the first transferred model; empty if none
};

class ModelSet {
 public:
  virtual ~ModelSet() = default;
  virtual ScoopModel& scoop() = 0;
  virtual PourModel& pour() = 0;
  /// What the fits were transferred from (nothing for models without transfer).
  [[nodiscard]] virtual TransferInfo transfer_info() const { return {}; }
  /// Refits both models (hyperparameters included) to all of the store's trials of the
  /// cell and material. Models with too few trials stay not ready.
  virtual void refit(const store::TrialStore& store, const std::string& cell,
                     const std::string& material) = 0;
};

/// One part of a cell as `granular status` reports it: ready, or why not.
struct PartStatus {
  std::string part;    ///< board, scale, robot, camera, store, models
  bool ready = false;  ///< the part can be used now
  std::string detail;  ///< what was seen (or why it is not ready)
};

struct CellBackends {
  /// Opens the in-process simulated cell. Throws UsageError for bad options.
  std::function<std::unique_ptr<CellSession>(const CellConfig&, const SimulatedCellOptions&)>
      open_simulated;
  /// Connects to a hardware cell (or the HIL rig). Empty when this build has no drivers.
  std::function<std::unique_ptr<CellSession>(const CellConfig&)> open_hardware;
  /// Builds the models of a cell and material from the store (fitted, or not ready).
  std::function<std::unique_ptr<ModelSet>(const store::TrialStore&, const CellConfig&)> make_models;
  /// The scoop models `--scoop-model` chooses from, by name, each a make_models (the first
  /// is the default, which make_models is). Empty: make_models only.
  std::vector<std::pair<std::string, std::function<std::unique_ptr<ModelSet>(
                                         const store::TrialStore&, const CellConfig&)>>>
      scoop_models;
  /// Probes each part of a hardware cell on its own (board, scale, robot, camera), so that
  /// one part down does not hide the others; never throws for a part that does not answer.
  /// Empty when this build has no drivers.
  std::function<std::vector<PartStatus>(const CellConfig&)> probe_hardware;
  /// The world mismatches the simulated cell offers, for `granular bench --list-mismatches`.
  std::vector<MismatchInfo> mismatches;
  /// The material presets the simulated cell offers (`--material` names), for the transfer
  /// bench, which holds each out in turn.
  std::vector<std::string> materials;
};

/// `backends` with make_models the scoop model `name` of scoop_models; empty name: as they
/// are. Throws UsageError naming the choices for a name it does not offer.
[[nodiscard]] CellBackends with_scoop_model(CellBackends backends, const std::string& name);

/// The help text of `--scoop-model` for `backends`' choices.
[[nodiscard]] std::string scoop_model_help(const CellBackends& backends);

}  // namespace granular::supervisor
