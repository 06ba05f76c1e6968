# A path timed as fast as the cables and winches allow (TOPP-RA), on the
# Sec. 7 robot: from rest at the centre of the static workspace (SEW) out to
# a turning point 0.33 m along +x (outside the SEW: zero velocity, not zero
# acceleration), across to a second turning point 0.30 m along -x, and back to
# rest. A stop much further out cannot be timed at all along a straight line:
# from rest a swing reaches at most about twice the distance to the SEW's edge.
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
  # A smooth geometric path through the waypoints, timed as fast as the
  # cable and winch limits allow (TOPP-RA).
  type: path
  waypoints: [[0.0, 0.0, -1.2], [0.33, 0.0, -1.2], [-0.3, 0.0, -1.2], [0.0, 0.0, -1.2]]
  stops: [1, 2]                # waypoints reached with zero velocity (first and last always)

output:
  # rate: 1000                 # Hz, rows at t = k / rate (default: 1000; 4000 for a linear drive)
  csv: out/path_two_turns_sec7.csv
