# An example cell file for a real cell: an IRB120 on an IRC5 (or OmniCore) controller, the
# end-effector board on a CAN adapter, a V4L2 camera. Copy it, then measure and set every
# value on your cell (docs/real-cell.md says how). Every key is required unless marked
# optional; an unknown key is an error. Units are in the names.
#
# The robot section agrees with the controller's side the product ships
# (host/hardware/controller: the RAPID module GranularEgm.mod, SIO.cfg and MOC.cfg): the
# UDPUC device, the EGM port, the comm timeout and the convergence bands. Change one side
# and change the other; the sample rate is the host's fixed 4 ms.
name: lab-irb120             # models and trials are kept per cell name and material
kind: hardware               # the host talks to the devices below; no simulation
source:                      # the source container, on the scale (robot base frame, mm)
  floor_centre_in_base_mm: [400, 0, 100]   # centre of its inner floor: measure it
  inner_diameter_mm: 65
  wall_height_mm: 30
target:                      # the target container, off the scale
  floor_centre_in_base_mm: [300, 220, 100]
  inner_diameter_mm: 50
  wall_height_mm: 40
material:
  name: silica_sand_70mesh   # a label on a hardware cell: models are kept per material
  density_mg_per_mm3: 1.5    # bulk density, for perception's mass map
scooper:
  floor_length_mm: 30
  floor_width_mm: 18
  wall_height_mm: 8
  tcp_offset_mm: 140         # tool0 z to the scoop floor centre
  capacity_mg: 800
can:
  interface: "socketcan:can0"  # the cell PC's CAN adapter
  node_id: 1                 # the end-effector board, 0..15
robot:
  address: "192.168.20.10"   # the controller's address on the cell network
  egm_port: 6510             # the UDP port the host listens on: SIO.cfg's RemotePortNumber
  feedback_timeout_ms: 200   # optional (default 200): a motion fails after this long without feedback
  egm_device: "EGM_CELL"     # optional (default EGM_CELL): the UDPUC device, SIO.cfg's Name
  comm_timeout_s: 1          # optional (default 1): the RAPID module's \CommTimeout
  convergence_band_deg: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]  # optional (default 0.1 each): +/- per joint
camera:
  device: "/dev/video0"      # a V4L2 device (or a folder of PNGs)
  width_px: 640
  height_px: 480
  container_centre_px: [320, 240]  # the source container's centre in the raw image: measure
  mm_per_px: 0.1625          # the nominal scale, used until `granular camera calibrate` has run
  exposure_ms: 10            # optional: lock the exposure (V4L2 units of 100 us: 100 here)
  white_balance_k: 4500      # optional: lock the white balance
  # calibration: {...}       # optional: written by `granular camera calibrate` (docs/real-cell.md)
scale:                       # optional (default board): the board's load cell over CAN, or a
  kind: board                # balance: {kind: mt-sics, device: /dev/ttyUSB0, baud: 9600} or
                             # {kind: mt-sics, tcp: HOST:PORT} (the board still vibrates)
limits:
  min_target_mg: 20
  max_target_mg: 200
  edge_case_below_mg: 3000   # below this source mass: edge case (pile building)
  reserve_mg: 300            # the source must hold target + reserve
  max_scoops: 30             # per dispense, then a cell fault
  max_pile_strokes: 12       # per scoop
  max_shakes: 400            # per dispense, then a cell fault
tolerance_mg: 1              # +/- around the target
