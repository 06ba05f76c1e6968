motion:
  # A smooth geometric path through the waypoints, timed as fast as the
  # cable and winch limits allow (TOPP-RA).
  type: path
  waypoints: [[0.0, 0.0, -1.2], [0.3, 0.0, -1.2], [0.0, 0.0, -1.2]]
  stops: [1]                   # waypoints reached with zero velocity (first and last always)

output:
  # rate: 1000   # Hz, rows at t = k / rate (default: 1000; 4000 for a linear drive)
  csv: out/path_general.csv
