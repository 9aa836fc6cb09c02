#pragma once
// The board's load cell, calibrated and identified as a person does it with known weights
// (`granular scale calibrate|identify`), over the board's own commands:
//
//   calibrate_load_cell: the empty pan is point 1 (0 mg), the known weight point 2
//     (Calibrate, measured by the board when the reading is stable), then the empty source
//     container is the zero (Zero: the host weighs the material in it), the day is recorded
//     (CalibrationDateSet) and the page read back (CalibrationInfo).
//   identify_pan: records the raw ADC while the person puts a weight on the pan (a step),
//     fits the pan's free response after the step,
//         counts(t) = m + exp(-sigma t) (B cos(w_d t) + C sin(w_d t)),
//         sigma = zeta w_n, w_d = w_n sqrt(1 - zeta^2),
//     over (f_n, zeta) (grids narrowing around the least residual; m, B, C by least squares
//     at each point), and stores f_n and zeta on the board (PanDynamicsSet).
//
// Both talk to a person through `instruct` (it returns when the person is ready: the CLI
// waits for Enter). They throw granular::CellFault when the board refuses or does not
// answer, and when what was measured cannot be a calibration (no step seen, a fit outside
// the board's ranges), naming what to do.
#include <functional>
#include <string>

#include "granular/common/clock.hpp"
#include "granular/endeffector/end_effector_client.hpp"

namespace granular::endeffector {

/// Tells the person what to do; returns when they are ready.
using Instruct = std::function<void(const std::string& instruction)>;

struct LoadCellCalibration {
  double gain_counts_per_g = 0.0;  ///< the board's new gain (Calibrate point 2's Ack)
  unsigned date_days = 0;          ///< recorded day, days since 1970-01-01
  CalibrationInfo info;            ///< the page as the board reports it afterwards
};

/// Waiting for the pan to settle at each step: the board refuses a point or the zero with
/// not_stable while the pan still rings (a weight just put on); with a clock the command is
/// asked again every `retry_pause` until `settle_timeout`, so the person need not wait
/// before going on. Without a clock (nullptr) not_stable is a CellFault at once.
struct CalibrationWait {
  Clock* clock = nullptr;
  Nanoseconds settle_timeout{std::chrono::seconds(15)};
  Nanoseconds retry_pause{std::chrono::milliseconds(250)};
};

/// Two-point calibration with `reference_mass_mg` (> 0, at most 1000 g) as the known
/// weight, recorded on day `date_days` (days since 1970-01-01).
LoadCellCalibration calibrate_load_cell(EndEffectorClient& board, double reference_mass_mg,
                                        unsigned date_days, const Instruct& instruct,
                                        const CalibrationWait& wait = {});

struct PanIdentificationSettings {
  double record_s = 5.0;        ///< raw samples recorded after the instruction, 2..60 s
  double fit_delay_ms = 30.0;   ///< the fit starts this long after the step is seen
  double min_step_sigmas = 30;  ///< a step must exceed this many noise SDs of the rest
};

struct PanIdentification {
  double natural_hz = 0.0;
  double damping = 0.0;
  double step_counts = 0.0;      ///< size of the step seen, ADC counts
  double residual_counts = 0.0;  ///< RMS residual of the fit
  std::size_t samples = 0;       ///< samples fitted
};

/// Fits a recorded step (times in s, raw counts). Throws granular::CellFault when no clear
/// step is in it or the fit leaves the board's ranges (0.1..50 Hz, damping 0.02..0.95).
PanIdentification fit_pan_step(const std::vector<double>& t_s, const std::vector<double>& counts,
                               const PanIdentificationSettings& settings = {});

/// Asks the person to put a weight on the pan, records, fits and stores the result on the
/// board (set_pan_dynamics); returns what was stored.
PanIdentification identify_pan(EndEffectorClient& board, Clock& clock, const Instruct& instruct,
                               const PanIdentificationSettings& settings = {});

/// Today (the host's calendar) as days since 1970-01-01.
[[nodiscard]] unsigned today_days_since_1970();
/// A day since 1970-01-01 as YYYY-MM-DD (UTC); "no date" for 0.
[[nodiscard]] std::string calendar_date(unsigned days_since_1970);

}  // namespace granular::endeffector
