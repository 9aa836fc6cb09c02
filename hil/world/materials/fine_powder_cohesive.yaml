# A fine cohesive powder: steep repose, pours late and in clumps, needs vibration.
# Every key carries its unit in its name; "-" means dimensionless. How the numbers were
# chosen: hil/world/README.md (calibration against the paper's Tables 1 and 2).
name: fine_powder_cohesive
description: "fine cohesive powder (e.g. flour-like, ~20 um particles); clumps, pours late and erratically"

# --- bulk ---
bulk_density_mg_per_mm3: 0.6    # mg/mm^3: poured bulk density
repose_angle_deg: 45.0          # deg: steepest stable slope of the height field
grain_mass_mg: 0.002            # mg: one grain (or clump); quantum of flow out of the scoop

# --- the blade against the material ---
grain_diameter_mm: 0.02         # mm: grain size (~20 um particles); the lip cuts this far below its edge
floor_film_mm: 0.1             # mm: (cohesive: it smears) the film a blade dragged along the floor leaves (cut = max(this, lip height - grain))
side_spill_fraction: 0.02       # -: share of the swept material spilled past the two ends of the blade
capture_max_fraction: 0.55      # -: best share of the on-blade material kept when the scoop lifts
capture_thin_layer_mm: 0.5     # mm: kept share *= t^3 / (t^3 + this^3), t = on-blade volume / area swept onto the blade
capture_optimal_pitch_deg: 25.0  # deg: scoop pitch (lip down) at which the kept share is best
capture_pitch_width_deg: 50.0    # deg: kept share *= 1 - ((pitch - optimum) / this)^2, floored at 0
capture_speed_ref_mm_per_s: 80.0 # mm/s: kept share *= 1 / (1 + (v / this)^2), v the mean blade speed
capture_noise_cv: 0.35          # -: coefficient of variation of the (log-normal) noise on the kept mass

# --- flow out of a tilted scoop ---
onset_empty_deg: 50.0           # deg: tilt at which a nearly empty scoop starts to pour
onset_full_deg: 32.0            # deg: tilt at which a full scoop starts to pour (linear in fill between)
flow_rate_per_s: 3.0e-4         # 1/(s deg^p): rate = this * m * (tilt - onset)^p * accel and vibration factors
flow_exponent: 2.0              # -: p, how steeply the rate grows with the excess tilt
flow_accel_gain_per_deg_per_s2: 0.002  # s^2/deg: rate factor (1 + this * |angular acceleration|)
retention_full_tilt_deg: 35.0  # deg: up to this tilt the scoop can hold its full capacity
retention_zero_tilt_deg: 80.0  # deg: from this tilt it holds nothing (linear in between)
spill_time_s: 0.1              # s: contents above what the tilt can hold leave with this time constant
pour_noise_cv: 0.15             # -: coefficient of variation of a per-pour log-normal factor on the rate
vibration_onset_drop_deg: 18.0  # deg: effective onset lowered by this at full vibration drive
vibration_rate_gain: 1.0        # -: rate factor (1 + this * drive) while flowing
consolidation_onset_gain_deg: 6.0   # deg: fully consolidated contents start to pour this much later
consolidation_time_s: 1.0       # s: time constant of consolidation of a level scoop at full drive

# --- appearance ---
colour_bgr: [232, 236, 238]     # 0..255: colour of a thick layer under the camera's light
camera_h0_mm: 0.25              # mm: coverage alpha = 1 - exp(-h / this) (thin layers look darker)
