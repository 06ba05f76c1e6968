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
  csv: out/periodic_sec7.csv
