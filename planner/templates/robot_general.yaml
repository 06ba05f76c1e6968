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
    # playback: cubic          # how the drive plays the rows: cubic (PVT) or linear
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
  # inertia: [0.5595, 0.5595, 1.119]
  com_offset: [0.0, 0.0, 0.0]  # m, real centre of mass minus P, body frame (default 0)
