# The built-in simulated cell with a rack of 20 target vials (target position 0 is `target`,
# positions 1-19 the list at the end): what `granular serve` and `granular bench --suite
# queue:20` dose a queue of vials into from one source. The same cell name as the built-in
# cell, so the models trained on it serve it: only the target positions differ.
name: simulated              # models and trials are kept per cell name and material
kind: simulated              # simulated: the in-process cell; hardware: CAN/EGM/camera below
source:                      # the source container, on the scale
  floor_centre_in_base_mm: [400, 0, 100]   # centre of its inner floor, robot base frame
  inner_diameter_mm: 65
  wall_height_mm: 30
target:                      # the target container, off the scale
  floor_centre_in_base_mm: [300, 220, 100]
  inner_diameter_mm: 50
  wall_height_mm: 40
material:
  name: silica_sand_70mesh   # simulated cell: the world's preset; hardware: a label
  density_mg_per_mm3: 1.5    # bulk density, for perception's mass map
scooper:
  floor_length_mm: 30
  floor_width_mm: 18
  wall_height_mm: 8
  tcp_offset_mm: 140         # tool0 z to the scoop floor centre
  capacity_mg: 800
can:
  interface: "mem:cell"      # mem:NAME | udp:127.0.0.1:PORT_BASE | socketcan:can0
  node_id: 1                 # the end-effector board, 0..15
robot:
  address: "127.0.0.1"       # the IRC5 (EGM over UDP)
  egm_port: 6510             # the UDP port the host listens on
  feedback_timeout_ms: 200    # optional (default 200): a motion fails after this long without feedback
  # Optional, what the controller is set up with (host/hardware/controller); the defaults
  # are the shipped RAPID module's. The simulated controller ignores them.
  egm_device: "EGM_CELL"      # the UDPUC device (transmission protocol) the RAPID module uses
  comm_timeout_s: 1           # the RAPID module's \CommTimeout
  convergence_band_deg: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]  # +/- per joint, the module's J1..J6 bands
camera:
  device: "sim"              # sim | a V4L2 device such as /dev/video0 | a folder of PNGs
  width_px: 640
  height_px: 480
  container_centre_px: [320, 240]
  mm_per_px: 0.1625
scale:                       # optional: what weighs the source container
  kind: board                # board (default): the end-effector board's load cell, over CAN
  # A hardware cell may weigh on a laboratory balance that speaks MT-SICS instead (the
  # board still drives the vibration motor), on a serial port or on Ethernet:
  #   scale: {kind: mt-sics, device: /dev/ttyUSB0, baud: 9600}   (baud optional, default 9600)
  #   scale: {kind: mt-sics, tcp: 192.168.1.50:4001}
limits:
  min_target_mg: 5
  max_target_mg: 200
  edge_case_below_mg: 3000   # below this source mass: edge case (pile building)
  reserve_mg: 300            # the source must hold target + reserve
  max_scoops: 30             # per dispense, then a cell fault (later scoops take fresh bands)
  max_pile_strokes: 12       # per scoop
  max_shakes: 400            # per dispense, then a cell fault
tolerance_mg: 1              # +/- around the target (0.2..5); a request may name its own
# The rack: 20 vials of the target's size at a 50 mm pitch on the +y side of the source (the
# side the scoop reaches when it empties: every position is planned by test_cell_rack).
target_positions_mm:         # optional: further target positions, floor centres [x, y, z], mm
  - [200, 165, 100]
  - [250, 165, 100]
  - [300, 165, 100]
  - [350, 165, 100]
  - [400, 165, 100]
  - [200, 220, 100]
  - [250, 220, 100]
  - [350, 220, 100]
  - [400, 220, 100]
  - [250, 275, 100]
  - [300, 275, 100]
  - [350, 275, 100]
  - [400, 275, 100]
  - [250, 330, 100]
  - [300, 330, 100]
  - [350, 330, 100]
  - [400, 330, 100]
  - [250, 110, 100]
  - [300, 110, 100]
