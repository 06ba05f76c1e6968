# p2p_single_sec7.yaml planned for a robot known only within the
# uncertainty: block at the end (the set of the robust-planning issue): the
# tensions are bounded over every mass and CoM of the set, and the smoothing
# kernel is widened (then tau_min raised) until the worst corners of the
# elastic errors keep every cable taut at every damping ratio of the range
# (docs/theory.md, Robust plans): 3.76 s instead of 2.50 s.
#
# One dynamic swing out of the static workspace and back (Mottola, Gosselin,
# Carricato 2019, Sec. 7, with point-to-point motions after Jiang & Gosselin
# 2016). From rest at the centre of the static workspace (SEW) the platform
# swings out to a target 0.7 m away -- three times the inradius (0.231 m) of
# the SEW prism -- reaches it with zero velocity but a non-zero acceleration
# (outside the SEW it cannot rest: there it hangs like a pendulum whose cable
# forces point into the A* triangle), and swings back to rest. Min-time,
# jerk-bounded and C2; every cable stays taut.
#
#   planner plan problems/p2p_single_sec7_uncertain.yaml
#   planner certify problems/p2p_single_sec7_uncertain.yaml out/p2p_single_sec7_uncertain.csv --runs 1000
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
  type: point-to-point
  start: [0.0, 0.0, -1.2]      # m, at rest inside the SEW (its centre, 1.2 m below Pi)
  targets: [[0.7, 0.0, -1.2]]  # m, reached with zero velocity, outside the SEW
  end: [0.0, 0.0, -1.2]        # m, at rest again (default: start)
  objective: min-time          # min-time | min-jerk | max-margin

output:
  # rate: 1000                 # Hz, rows at t = k / rate (default: 1000; 4000 for a linear drive)
  csv: out/p2p_single_sec7_uncertain.csv

# What is not known exactly (every key optional, 0 = exact).
uncertainty:
  mass: 0.10                   # relative: the real mass lies in m (1 +- 0.10)
  com_offset: 0.01             # m: the real centre of mass within this of P
  length_error: 0.001          # m: each cable's length error within +- this
  stiffness: 0.3               # relative: each cable's EA within EA (1 +- 0.3)
  winch_lag: 0.005             # s: each winch lags its command by up to this (first order)
  # The damping ratio, measured to lie in this range. Left out, the range is
  # 0 to 4 x the nominal ratio (0.05), and then no plan holds this set: an
  # undamped robot with EA 30 % low and the mass 10 % high rings a cable
  # slack (planner plan exits 1 and names that corner).
  damping: [0.01, 0.2]
