motion:
  # Targets reached with zero velocity (not zero acceleration: outside the
  # static workspace the platform cannot rest), then back to rest.
  type: point-to-point
  start: [0.0, 0.0, -1.2]      # m, at rest inside the static workspace
  targets: [[0.7, 0.0, -1.2], [-0.4, 0.5, -1.2]]
  end: [0.0, 0.0, -1.2]        # m, at rest (default: start)
  objective: min-time          # min-time | min-jerk | max-margin

output:
  # rate: 1000   # Hz, rows at t = k / rate (default: 1000; 4000 for a linear drive)
  csv: out/point_to_point_general.csv
