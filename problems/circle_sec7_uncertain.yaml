# The paper's experiment (circle_sec7.yaml) with what is not known exactly
# about the real robot (the uncertainty: block at the end). The plan holds for
# all of it: every tension stays within the limits at every mass and CoM of
# the set, and the worst corners of the elastic errors keep every cable taut
# (docs/theory.md, Robust plans). `planner certify` plays the exported CSV on
# elastic simulations with errors drawn from the set and says how likely a
# cable is to go slack (docs/certify.md).
#
#   planner plan problems/circle_sec7_uncertain.yaml
#   planner certify problems/circle_sec7_uncertain.yaml out/circle_sec7_uncertain.csv --runs 300
robot:
  mass: 2.0                    # kg, platform mass
  gravity: 9.81                # m/s^2, acting along -z
  # The layout of paper Sec. 7: the auxiliary points A*_ij at the side
  # midpoints of an equilateral triangle, platform points on a regular
  # hexagon centred on the centre of mass P (special architecture, sigma = 1/2).
  # platform_radius must exceed frame_side / 2, else neighbouring cables cross.
  layout:
    type: triangle-hexagon
    frame_side: 1.6            # m, side of the frame triangle
    platform_radius: 0.9       # m, circumradius of the platform hexagon
    frame_height: 0.0          # m, z of the frame points
  limits:
    tension: [1.0, 150.0]      # N per cable: [safety minimum, maximum]
    cable_length: [0.3, 4.5]   # m
    singularity_margin: 0.3    # m, P stays this far below plane Pi
    constraint_margin: 0.02    # constraint-singularity index kappa stays above this
    cable_clearance: 0.005     # m between cables of different parallelograms
  winch:                       # the same for the three winches
    drum_radius: 0.05          # m
    pitch: 0.0                 # m per drum turn (0: plain drum)
    gear_ratio: 10.0           # motor turns per drum turn
    max_speed: 600.0           # rad/s at the motor
    max_acceleration: 20000.0  # rad/s^2 at the motor
    max_jerk: 2000000.0        # rad/s^3 at the motor
  # home: [0, 0, -1.2]         # where the encoders read zero (default: the SEW centre)

motion:
  # A horizontal ellipse p(t) = center + u cos(w t) + v sin(w t), reached from
  # rest by a swing-up and left again back to rest.
  type: periodic
  shape: ellipse
  center: [0.0, 0.0, -1.2]     # m
  u: [0.6, 0.0, 0.0]          # m, first semi-axis
  v: [0.0, 0.6, 0.0]          # m, second semi-axis
  frequency: natural           # rad/s, or natural for the special frequency w* = sqrt(g / h*)
  cycles: 3
  transition: {from_rest: [0.0, 0.0, -1.2], to_rest: [0.0, 0.0, -1.2]}

output:
  # rate: 1000                 # Hz, rows at t = k / rate (default: 1000; 4000 for a linear drive)
  csv: out/circle_sec7_uncertain.csv

# What is not known exactly (every key optional, 0 = exact): what the plan
# must hold for, and what `planner certify` draws its errors from.
uncertainty:
  mass: 0.10                   # relative: the real mass lies in m (1 +- 0.10)
  com_offset: 0.01             # m: the real centre of mass within this of P
  length_error: 0.001          # m: each cable's length error within +- this
  stiffness: 0.3               # relative: each cable's EA within EA (1 +- 0.3)
  winch_lag: 0.005             # s: each winch lags its command by up to this (first order)
