# A target beyond the reach of one swing. Released from rest, the platform
# swings like a pendulum hinged inside the A* triangle, and one swing carries
# it about twice the triangle's extent towards the target (~0.5 m along +x
# here). A target 1 m out needs a back-swing first: the planner swings the
# platform back (x < 0) and up, then throws it out to the target, which it
# reaches with zero velocity, and brings it back to rest. With x >= 0 imposed
# on the way out no motion reaches it (tests/test_point_to_point.py).
#
#   planner plan problems/p2p_backswing_sec7.yaml --plot out/p2p_backswing_sec7.png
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
  start: [0.0, 0.0, -1.2]      # m, at rest at the centre of the SEW
  targets: [[1.0, 0.0, -1.2]]  # m, 4.3 SEW inradii out: beyond a single swing
  objective: min-time          # end defaults to the start

output:
  # rate: 1000                 # Hz, rows at t = k / rate (default: 1000; 4000 for a linear drive)
  csv: out/p2p_backswing_sec7.csv
