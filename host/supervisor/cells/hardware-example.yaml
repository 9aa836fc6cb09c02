# An example cell file for a real cell: an ABB IRB120 on an IRC5 (RobotWare 6) or OmniCore
# (RobotWare 7) controller, the end-effector board on a CAN adapter, a V4L2 camera above the
# source container. Copy it, then measure and set every value on your cell; docs/real-cell.md
# walks through it. Every key is required unless marked optional; an unknown key is an error
# that names it. Units are in the key names: mm, mg, deg, s, ms, px.
#
# Frames: positions are in the robot's BASE frame (x forward, y left, z up, origin at the
# centre of the base's foot on the table), as the FlexPendant's jogging window shows them
# with work object wobj0.
#
# The robot section agrees with the controller's side the product ships
# (host/hardware/controller: the RAPID module GranularEgm.mod, SIO.cfg and MOC.cfg): the
# UDPUC device, the EGM port, the comm timeout and the convergence bands. Change one side
# and change the other; the sample rate is the host's fixed 4 ms.
name: lab-irb120             # a label of your choice; models and trials are kept per cell name and material
kind: hardware               # hardware: the host talks to the devices below (simulated: the built-in simulation)
source:                      # the source container, standing on the scale
  floor_centre_in_base_mm: [400, 0, 100]   # mm, base frame: the centre of its INNER floor. Jog the scoop's floor centre there (tool = the scoop, wobj0) and read x, y, z off the FlexPendant
  inner_diameter_mm: 65      # mm: inside diameter at the floor, callipers
  wall_height_mm: 30         # mm: inner floor to rim, the callipers' depth rod
target:                      # the target container, off the scale, where the dose goes
  floor_centre_in_base_mm: [300, 220, 100]  # mm, base frame: as for the source
  inner_diameter_mm: 50      # mm, callipers
  wall_height_mm: 40         # mm, depth rod
material:
  name: silica_sand_70mesh   # a label on a hardware cell: models are kept per material
  density_mg_per_mm3: 1.5    # mg/mm^3, loose bulk density: pour 10 mL (10000 mm^3) into a measuring cylinder without tapping, weigh it in mg, divide by 10000
scooper:                     # the scoop the flange carries (scoop frame: docs/conventions.md)
  floor_length_mm: 30        # mm: inside length of the scoop's flat floor, heel to lip (the pouring edge)
  floor_width_mm: 18         # mm: inside width of the floor
  wall_height_mm: 8          # mm: height of the side walls above the floor
  tcp_offset_mm: 140         # mm: along tool0's z, from the flange face to the scoop floor's inner surface at its centre; a ruler, or the z of the controller's tool calibration (4-point TCP method)
  capacity_mg: 800           # mg: what a level-full scoop holds: fill it level, tip it out onto the scale, read
can:
  interface: "socketcan:can0"  # the cell PC's CAN adapter (ip link show lists it; bring it up at 1 Mbit/s, docs/real-cell.md)
  node_id: 1                 # 0..15: the end-effector board's node id, as set in its firmware (the shipped default is 1)
robot:
  address: "192.168.20.10"   # IPv4: the controller's address on the cell network (FlexPendant: Control Panel > Configuration > Communication > IP Setting); EGM packets from any other address are ignored
  egm_port: 6510             # UDP port the host listens on: SIO.cfg's RemotePortNumber
  feedback_timeout_ms: 200   # optional (default 200, 20..10000) ms: a motion fails after this long without feedback (the controller sends every 4 ms)
  egm_device: "EGM_CELL"     # optional (default EGM_CELL): the UDPUC device, SIO.cfg's Name and the RAPID module's egm_device
  comm_timeout_s: 1          # optional (default 1, 0.1..60) s: the RAPID module's \CommTimeout
  convergence_band_deg: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]  # optional (default 0.1 each, (0, 5]) deg: +/- per joint, the module's band_j1..band_j6
  max_reference_deviation_deg: 10  # optional (default 10, 0.5..45) deg: the host never sends a reference further than this from the feedback. 10 covers the servo lag and some 20 ms of network delay at the planned speeds; for a slower link add 0.2 deg per ms of end-to-end delay (ping the controller from the cell PC, round trip)
  speed_scale: 0.25          # optional (default 1, 0.1..1): every motion replayed this much slower on the same path; 0.25 for the first runs of a new cell (docs/real-cell.md), --speed-scale overrides it
  home_height_mm: 80         # optional (default 80, 20..400) mm: the scoop floor's height above the source floor at home; granular teach --point home writes it
camera:
  device: "/dev/video0"      # a V4L2 device (v4l2-ctl --list-devices) or a folder of PNG images
  width_px: 640              # px: a frame size the camera offers (v4l2-ctl --list-formats-ext)
  height_px: 480             # px
  container_centre_px: [320, 240]  # px (u right, v down): the centre of the source container's inner rim in an image (granular perceive, or any image viewer)
  mm_per_px: 0.1625          # mm/px, nominal (used until granular camera calibrate has run): inner_diameter_mm divided by the inner rim's diameter in pixels, in the same image
  exposure_ms: 10            # optional, ms: lock the exposure (V4L2 counts it in 100 us: 100 here); leave out for the camera's automatic exposure
  white_balance_k: 4500      # optional, K: lock the white balance (1000..15000); leave out for automatic white balance
  # calibration: {...}       # optional: written by granular camera calibrate (docs/real-cell.md); until then mm_per_px above is used
scale:                       # optional (default board): what weighs the source container
  kind: board                # board: the end-effector board's load cell over CAN. Or a balance that speaks MT-SICS:
                             # {kind: mt-sics, device: /dev/ttyUSB0, baud: 9600} (baud optional, default 9600) or
                             # {kind: mt-sics, tcp: HOST:PORT}; the board still drives the vibration motor.
                             # mt-sics only, all optional: settle: estimate (default: the host's fit of the balance's
                             # SIR stream, about half the time of the balance's stable flag; the stable weight S when the
                             # fit does not converge) or stable-flag (always S); update_rate_hz: 20 (the balance's SIR
                             # readings per second, its manual or granular scale read --samples 100); pan_natural_hz: 0.8
                             # and pan_damping: 0.8 (how a load step rings down on the balance's display)
limits:
  min_target_mg: 5           # mg: smallest dose granular dispense accepts
  max_target_mg: 200         # mg: largest dose (at most 1000)
  edge_case_below_mg: 3000   # mg: below this mass in the source, it is an edge case (pile building first)
  reserve_mg: 300            # mg: the source must hold the target plus this, else the dispense is refused
  max_scoops: 30             # per dispense, then a cell fault
  max_pile_strokes: 12       # per scoop (0: never build piles)
  max_shakes: 400            # per dispense, then a cell fault
tolerance_mg: 1              # mg: +/- around the target that counts as a hit (0.2..5; --tolerance-mg overrides)
keep_out:                    # optional: boxes in the base frame (mm) that no planned motion may enter (flange, tool and scoop checked along every trajectory)
  - name: "shelf"            # a label the refusal names: here a shelf right of the robot
    min_mm: [100, -450, 0]  # mm, base frame: the box's lowest corner (x, y, z); measure with the scoop's tip jogged to the object's corners
    max_mm: [350, -300, 400]  # mm, base frame: the highest corner; every axis above min_mm
