# A general layout whose frame is not level (plane Pi is tilted, so h* is
# measured vertically from the centre up to Pi, not from the frame's mean
# height) and whose centre of mass lies off the segments B_iB_j (the tension
# ratios change with the pose). The platform starts from rest at home, moves
# (Ruckig, jerk-limited) to the centre, swings up into an ellipse at w*,
# circles, swings down and returns home.
robot:
  mass: 3.0                    # kg
  gravity: 9.81                # m/s^2
  # Six cables; pairs (1,2), (3,4), (5,6) are parallelograms:
  # frame_i - frame_j = platform_i - platform_j. Platform points are relative
  # to the centre of mass P, which here lies off the segments B_iB_j and off
  # the plane of the B_i (general architecture: the tension ratios change with
  # the pose), and the frame is not level (plane Pi is tilted).
  cables:
    - {frame: [ 0.940000, -0.491880,  0.060000], platform: [ 0.940000, -0.030000, 0.060000]}
    - {frame: [-0.860000, -0.491880,  0.060000], platform: [-0.860000, -0.030000, 0.060000]}
    - {frame: [-0.051000,  1.055305,  0.186000], platform: [-0.451000,  0.824365, 0.066000]}
    - {frame: [ 0.890000, -0.578483,  0.180000], platform: [ 0.490000, -0.809423, 0.060000]}
    - {frame: [-0.810000, -0.578483, -0.020000], platform: [-0.410000, -0.809423, 0.060000]}
    - {frame: [ 0.041000,  0.905421, -0.026000], platform: [ 0.441000,  0.674481, 0.054000]}
  limits:
    tension: [1.0, 200.0]
    cable_length: [0.3, 4.5]
    singularity_margin: 0.3
  winch:
    drum_radius: 0.04
    gear_ratio: 8.0
    max_speed: 800.0
    max_acceleration: 30000.0

motion:
  # A horizontal ellipse p(t) = center + u cos(w t) + v sin(w t), reached from
  # rest by a swing-up and left again back to rest.
  type: periodic
  shape: ellipse
  center: [0.0, 0.0, -1.2]     # m
  u: [0.5, 0.0, 0.0]          # m, first semi-axis
  v: [0.0, 0.4, 0.0]          # m, second semi-axis
  frequency: natural           # rad/s, or natural for the special frequency w* = sqrt(g / h*)
  cycles: 3
  transition: {from_rest: [-0.03, 0.0, -0.6], to_rest: [-0.03, 0.0, -0.6]}

output:
  # rate: 1000                 # Hz, rows at t = k / rate (default: 1000; 4000 for a linear drive)
  csv: out/ellipse_general_tilted.csv
