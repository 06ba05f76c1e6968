# An optimised figure-eight (lemniscate of Gerono, 1.2 m across, twice the
# width of the static workspace) on the Sec. 7 robot. A figure-eight has no
# closed-form feasibility: the planner looks for the periodic C2 motion
# closest to it that keeps every cable taut and within the winch limits
# (CasADi + IPOPT, period chosen in [1.5, 4] s), swings up into it from rest
# at the centre, follows it three times, and swings back down to rest. It
# reports how far it had to deviate from the reference and what binds.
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
  # The reference p = center + u sin(phi) + v sin(phi) cos(phi); the motion is
  # the feasible periodic trajectory closest to it.
  type: periodic
  shape: figure-eight
  center: [0.0, 0.0, -1.2]     # m
  u: [0.6, 0.0, 0.0]          # m, half the width across the two lobes
  v: [0.0, 0.6, 0.0]          # m, twice the height of a lobe
  period: [1.5, 4.0]           # s: a range lets the optimiser choose
  nodes: 100                   # transcription intervals over one period
  cycles: 3
  transition: {from_rest: [0.0, 0.0, -1.2], to_rest: [0.0, 0.0, -1.2]}

output:
  # rate: 1000                 # Hz, rows at t = k / rate (default: 1000; 4000 for a linear drive)
  csv: out/figure_eight_sec7.csv
