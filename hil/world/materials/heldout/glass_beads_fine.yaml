# Soda-lime glass microspheres, 100-200 um: a very free-flowing, fine material.
# Written from physical properties before any run on it (see README.md): true density
# 2.5 g/cm^3, random loose packing ~0.6 -> bulk 1.5 mg/mm^3; angle of repose ~24 deg;
# median 150 um; Hausner ratio ~1.05 (excellent flow, no cohesion).
name: glass_beads_fine
description: "soda-lime glass microspheres, 100-200 um, very free flowing (held out)"

# --- bulk ---
bulk_density_mg_per_mm3: 1.5   # mg/mm^3: loose bulk density (2.5 g/cm^3 x 0.6 packing)
repose_angle_deg: 24.0         # deg: angle of repose of spherical glass beads
grain_mass_mg: 0.0044          # mg: one 150 um sphere: pi/6 (0.15 mm)^3 x 2.5 mg/mm^3

# --- the blade against the material ---
grain_diameter_mm: 0.15        # mm: median bead diameter
floor_film_mm: 0.005           # mm: beads roll off the floor: a thinner film than sand
side_spill_fraction: 0.08      # -: spheres roll past the blade ends more readily than angular sand
capture_max_fraction: 0.22     # -: a lifted blade keeps less of a free-flowing material
capture_thin_layer_mm: 0.5     # mm: thin layers slide off a blade sooner than sand's
capture_optimal_pitch_deg: 25.0  # deg: the blade geometry's optimum, as for the sand
capture_pitch_width_deg: 50.0    # deg: as for the sand (a property of the blade)
capture_speed_ref_mm_per_s: 70.0 # mm/s: beads slide off a faster blade a little sooner
capture_noise_cv: 0.25         # -: as for the sand

# --- flow out of a tilted scoop ---
onset_empty_deg: 22.0          # deg: just under the repose angle (sand: 30 for 32)
onset_full_deg: 12.0           # deg: a full scoop's inclined surface starts earlier
flow_rate_per_s: 0.022         # 1/(s deg^p): faster than sand (0.016): no interlocking of grains
flow_exponent: 0.6             # -: as for the sand
flow_accel_gain_per_deg_per_s2: 0.002  # s^2/deg: as for the sand
retention_full_tilt_deg: 30.0  # deg: holds its capacity to a lower tilt than sand (35)
retention_zero_tilt_deg: 75.0  # deg: empties by a lower tilt than sand (80)
spill_time_s: 0.08             # s: excess leaves a little faster than sand's 0.1 s
pour_noise_cv: 0.05            # -: uniform spheres pour more evenly than sand (0.06)
vibration_onset_drop_deg: 10.0 # deg: less to loosen: vibration lowers the onset less
vibration_rate_gain: 0.4       # -: and raises the rate less
consolidation_onset_gain_deg: 1.0  # deg: spheres barely consolidate (sand 3)
consolidation_time_s: 1.5      # s: as for the sand

# --- appearance ---
colour_bgr: [205, 210, 210]    # 0..255: clear glass beads in bulk look light grey-white
camera_h0_mm: 0.25             # mm: translucent beads need a thicker layer to cover the floor
