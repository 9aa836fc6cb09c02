# Motion primitives of the dispensing method: the speeds and heights a careful operator
# allows next to a 0.1 mg balance. Loaded at start by granular::motion::PrimitiveSettings.
# Units are in the key names (deg, mm, s). Positions of the containers come from the cell
# configuration (docs/conventions.md defaults), not from here.

# The default scoop, for code without a cell file (benchmarks, `granular robot`): a cell's
# primitives take the scoop's dimensions and TCP from the cell file's scooper section.
scoop:                      # the scoop frame's geometry (origin: centre of the floor)
  floor_length_mm: 30       # lip at +15 mm
  floor_width_mm: 18
  wall_height_mm: 8

# What the controller permits: every planned trajectory is checked against these (finite
# differences at 4 ms). Speeds: ABB datasheet. Accelerations/jerks are not published; these
# are what the wrist needs for the fine-tune shake (a 2 deg, 3 Hz tilt) with margin.
robot_limits:
  max_speed_deg_per_s:  [250, 250, 250, 320, 320, 420]
  max_accel_deg_per_s2: [1500, 1500, 1500, 2500, 2500, 3000]
  max_jerk_deg_per_s3:  [60000, 60000, 60000, 100000, 100000, 120000]

# Joint moves (travel between containers, home) are timed with these: about a third of the
# datasheet speeds, accelerations an eighth of the controller's, so the table and the scale
# are not shaken (the simulated world couples the scoop's acceleration near the scale into
# the reading; the settle criterion waits it out). At a fifth of the speeds, as before,
# every dispense spent most of its time travelling (a scoop 9.9 s, the paper's 3-8 s).
move_limits:
  max_speed_deg_per_s:  [90, 90, 90, 120, 120, 160]
  max_accel_deg_per_s2: [180, 180, 180, 270, 270, 360]
  max_jerk_deg_per_s3:  [1600, 1600, 1600, 2400, 2400, 3200]

# Straight moves of the scoop outside the containers.
tool_free_space:
  max_speed_mm_per_s: 150
  max_accel_mm_per_s2: 500
  max_jerk_mm_per_s3: 4000
  max_angular_speed_deg_per_s: 90
  max_angular_accel_deg_per_s2: 360
  max_angular_jerk_deg_per_s3: 3000

# Straight moves into, out of and inside a container (lifting a full scoop).
tool_in_container:
  max_speed_mm_per_s: 30
  max_accel_mm_per_s2: 120
  max_jerk_mm_per_s3: 1000
  max_angular_speed_deg_per_s: 40
  max_angular_accel_deg_per_s2: 150
  max_angular_jerk_deg_per_s3: 1200

heights:
  hover_height_mm: 45        # scoop floor above the source floor when hovering (rim: 30)
  transfer_clearance_mm: 40  # above the highest rim while travelling between containers
  home_height_mm: 80         # scoop floor above the source floor at home
  lip_clearance_mm: 0.15     # blade above the container floor while scraping/scooping
  wall_clearance_mm: 1.0     # scoop body to the container's inner wall

pile_stroke:                 # how a pile-building stroke (Primitives::pile_stroke) is realised
  # The blade rides the floor heel first and pushes a front of material ahead of it. The
  # world (and sand) respond to the blade's path, its height and heel-first motion, not to
  # the pitch, so the pitch is free: steep first (the shortest scoop footprint, so the stroke
  # ends nearest the wall). Steep strokes with the lip toward the robot base pass the wrist
  # singularity (axis 5 at 0) and with the lip away from it axis 5's limit; turning the scoop
  # about the vertical (yaw offset from heel first; the blade then sweeps a band
  # cos(offset) x its width) keeps the wrist clear. Candidates are tried in this order.
  pitches_deg: [65, 50]
  yaw_offsets_deg: [0, 20, 40, 60]   # magnitudes; the side away from the arm's plane first
  reach_fractions: [1.0, 0.85, 0.7, 0.55, 0.4]  # of the stroke, from its start, if the full one fails
  turns_deg: [30, 60]                # last resort: the stroke turned about its end point
  max_radius_mm: 20                  # the end (the pile's place) pulled radially inside this
  start_max_radius_mm: 21            # the start pulled inside this: the blade reaches the
                                     # material by the wall (the wall check refuses the rest)
  min_length_mm: 5                   # shorter strokes are not worth a motion

pour:                        # bulk pour over the source (the GPR's parameters)
  min_angle_deg: 30          # the paper's bounds on the pour "joint angle" (tilt)
  max_angle_deg: 80
  max_tilt_speed_deg_per_s: 90
  max_tilt_accel_deg_per_s2: 600   # times the acceleration factor (0.1..1)
  max_tilt_jerk_deg_per_s3: 6000   # times the acceleration factor
  hold_s: 1.0                # hold at the angle before returning level
  yaw_deg: -90               # lip direction (base frame) for pour and shake: sideways keeps
                             # the wrist (axis 5) far from its singularity and limits
  return_accel_factor: 0.3   # returning level (and every other tilt) uses this factor

shake:                       # fine-tune shake limits
  max_amplitude_deg: 8
  max_frequency_hz: 6
  max_count: 50

empty:                       # emptying into the target container
  tilt_deg: 115              # 25 deg past vertical: axis 5 reaches its 120 deg limit near 119
  yaw_deg: -90               # lip direction over the target (best reach there)
  hold_s: 2.0
  height_above_rim_mm: 30

level:
  hold_s: 1.0                # default hold of level_and_hold (scale settling)

demonstrations:              # CSV of timestamped scoop poses, relative to this file
  scoop: demos/scoop.csv
  scrape: demos/scrape.csv
  # How long the replayed strokes take (the demonstrations' own: scoop 7.5 s, scrape 8.5 s).
  # A scoop in 3 s kept what the 7.5 s one kept (six simulated seeds from 3500 mg, within
  # noise). A scrape faster than about 6 s left the simulated world's pushed front
  # behind: at 3.5 s a stroke from 1200 mg pushed 88 mg instead of 381 mg and the piles
  # never grew (75 mg from 1202 mg gave up after 20 scoops).
  scoop_duration_s: 3.0
  scrape_duration_s: 6.0
