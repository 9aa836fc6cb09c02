# Granulated (table) sugar: sucrose crystals, ~0.45 mm, free flowing when dry.
# Written from physical properties before any run on it (see README.md): crystal density
# 1.59 g/cm^3, loose bulk density ~0.85 g/cm^3; angle of repose ~35 deg; median 450 um;
# Hausner ratio ~1.15 (good flow, slightly more cohesive than sand).
name: granulated_sugar
description: "granulated sugar, ~0.45 mm sucrose crystals, free flowing when dry (held out)"

# --- bulk ---
bulk_density_mg_per_mm3: 0.85  # mg/mm^3: loose bulk density of granulated sugar
repose_angle_deg: 35.0         # deg: angle of repose of dry granulated sugar
grain_mass_mg: 0.076           # mg: one 0.45 mm crystal: pi/6 (0.45 mm)^3 x 1.59 mg/mm^3

# --- the blade against the material ---
grain_diameter_mm: 0.45        # mm: median crystal size
floor_film_mm: 0.02            # mm: angular crystals: a little more left on the floor than sand
side_spill_fraction: 0.04      # -: angular crystals roll less past the blade ends than sand
capture_max_fraction: 0.33     # -: a lifted blade keeps a little more than sand's 0.30
capture_thin_layer_mm: 0.6     # mm: a layer must be a few crystals thick to stay on the blade
capture_optimal_pitch_deg: 25.0  # deg: the blade geometry's optimum, as for the sand
capture_pitch_width_deg: 50.0    # deg: as for the sand (a property of the blade)
capture_speed_ref_mm_per_s: 80.0 # mm/s: as for the sand
capture_noise_cv: 0.3          # -: coarser grains: a few crystals more or less show more

# --- flow out of a tilted scoop ---
onset_empty_deg: 33.0          # deg: just under the repose angle (sand: 30 for 32)
onset_full_deg: 19.0           # deg: a full scoop's inclined surface starts earlier
flow_rate_per_s: 0.013         # 1/(s deg^p): slower than sand (0.016): angular, slightly cohesive
flow_exponent: 0.6             # -: as for the sand
flow_accel_gain_per_deg_per_s2: 0.002  # s^2/deg: as for the sand
retention_full_tilt_deg: 37.0  # deg: holds its capacity to a slightly higher tilt than sand
retention_zero_tilt_deg: 82.0  # deg: empties by a slightly higher tilt than sand
spill_time_s: 0.12             # s: excess leaves a little slower than sand's 0.1 s
pour_noise_cv: 0.08            # -: coarser, angular: more irregular pours than sand (0.06)
vibration_onset_drop_deg: 12.0 # deg: as for the sand
vibration_rate_gain: 0.5       # -: as for the sand
consolidation_onset_gain_deg: 4.0  # deg: angular crystals interlock more than sand (3)
consolidation_time_s: 1.5      # s: as for the sand

# --- appearance ---
colour_bgr: [235, 235, 235]    # 0..255: white
camera_h0_mm: 0.3              # mm: translucent crystals, large grains: a thick layer to cover
