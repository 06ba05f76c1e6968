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
    # playback: cubic          # how the drive plays the rows: cubic (PVT) or linear
  # home: [0, 0, -1.2]         # where the encoders read zero (default: the SEW centre)
  # The real platform, beyond the paper's rigid model: used by the
  # stretch-compensated export and by the elastic simulation (the gate of
  # `planner plan`, `planner simulate`, `planner check`).
  elasticity:
    stiffness: 1.0e+5          # N, EA per cable: one value or a list of six (default
                               # 1.0e+5, a 2 mm braided Dyneema line: an assumption)
    damping: 0.05              # damping ratio of the cable bounce mode (default 0.05)
  # Inertia about the centre of mass, kg m^2, body axes: [Ixx, Iyy, Izz] or a
  # 3x3 matrix. Default: a thin hexagonal plate of this mass and platform
  # size, the values shown here.
  # inertia: [0.3375, 0.3375, 0.675]
  com_offset: [0.0, 0.0, 0.0]  # m, real centre of mass minus P, body frame (default 0)
