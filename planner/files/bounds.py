"""The bounds of the package's inputs: the largest values, sizes and work
a problem file, a sweep or a command's option may ask for.

Plain numbers, no import: the schema (:mod:`planner.files.schema`) builds its
pydantic fields on them, and the command line bounds its options with them
without importing pydantic at start-up.  docs/problem-files.md lists them.
"""

# Finite upper bounds of the numbers, far beyond any cable robot, so that no
# computation downstream overflows (a value like 1e308 is refused here, at its
# key, and not later as a numpy overflow).  docs/problem-files.md lists them.

#: Largest |coordinate| and largest length (points, semi-axes, frame side,
#: platform radius, cable lengths, drum radius, margins), m.
MAX_LENGTH = 1e3
#: Smallest drum radius, m.
MIN_DRUM_RADIUS = 1e-4
#: Platform mass, kg: [MIN_MASS, MAX_MASS].
MIN_MASS = 1e-3
MAX_MASS = 1e4
#: Gravity, m/s^2: [MIN_GRAVITY, MAX_GRAVITY].
MIN_GRAVITY = 0.1
MAX_GRAVITY = 1e3
#: Largest tension limit, N.
MAX_TENSION = 1e9
#: Largest cable axial stiffness EA, N (a steel rope of 1 cm^2 has 2e7 N).
MAX_STIFFNESS = 1e12
#: Largest damping ratio.
MAX_DAMPING = 100.0
#: Largest damping ratio of an ``uncertainty.damping`` range (critical damping).
MAX_DAMPING_RATIO = 1.0
#: Largest winch tracking lag, s (``uncertainty.winch_lag``, ``simulate --lag``).
MAX_WINCH_LAG = 10.0
#: Gear ratio, motor turns per drum turn: [MIN_GEAR_RATIO, MAX_GEAR_RATIO].
MIN_GEAR_RATIO = 1e-3
MAX_GEAR_RATIO = 1e6
#: Longest joint name of ``robot.winch.joint_names``, characters.
MAX_JOINT_NAME = 100
#: Largest winch limits at the motor: rad/s, rad/s^2, rad/s^3.
MAX_MOTOR_SPEED = 1e6
MAX_MOTOR_ACCELERATION = 1e9
MAX_MOTOR_JERK = 1e12
#: Largest ellipse frequency, rad/s, and largest period of an optimised shape, s.
MAX_FREQUENCY = 1e3
MAX_PERIOD = 1e3

# Sizes: every list a planner allocates for is bounded here.
#: Largest number of point-to-point targets.
MAX_TARGETS = 50
#: Largest number of path waypoints (the stops are among them, each once).
MAX_WAYPOINTS = 200
#: Largest number of points of a ``shape: points`` curve.
MAX_POINTS = 200
#: Transcription intervals (``nodes``) of an optimised periodic shape.
MIN_TRANSCRIPTION_NODES, MAX_TRANSCRIPTION_NODES = 10, 2000
#: Full-amplitude cycles of a periodic motion.
MAX_CYCLES = 1000

# Work: the planners, the verifier, the elastic gate and the exporter hold
# arrays of about (rate + verification rate) samples per second of motion.
# :func:`planner.problem.problem.work_estimate` estimates a motion's duration from
# the file alone and refuses a plan whose samples would pass these limits
# (peak memory below 1 GB, measured: docs/problem-files.md).
#: The verifier's rate floor, Hz: planners verify at no less, whatever the output rate
#: (a coarse export rate must not hide a violation between its samples).
VERIFY_RATE = 2000.0
#: Largest samples of a plan: estimated duration x (rate + verification rate)
#: x the motion's :data:`WORK_FACTOR`.
MAX_SAMPLES = 1.0e6
#: Memory per sample of each kind of motion relative to an ellipse's
#: (measured: an optimised shape's orbit and a point-to-point plan's
#: re-plans keep more arrays per sample).
WORK_FACTOR = {"ellipse": 1.0, "optimised shape": 3.0, "point-to-point": 1.5, "path": 1.0}
#: Largest steps of the elastic simulation (the gate of ``plan``): estimated
#: duration x steps per second, max(rate, omega_max / 0.5) with omega_max
#: bounded from the cable stiffness (:func:`planner.problem.problem.work_estimate`).
MAX_SIMULATION_STEPS = 1.0e7
#: Longest CSV ``planner certify`` plays: it holds the CSV's columns whole
#: (0.2 kB a row) for its runs.  ``planner simulate`` and ``check`` stream
#: the simulation window by window in flat memory
#: (:func:`planner.simulate.simulate_stream`): only MAX_SIMULATION_STEPS
#: bounds them, and with it their rows (at least one step a row).
MAX_SIMULATION_ROWS = 500_000
#: omega_max * dt of the simulation's step (:data:`planner.simulate.STEP_FACTOR`).
SIMULATION_STEP_FACTOR = 0.5
#: Swing-up and swing-down cycles (each) the estimate of a periodic motion assumes.
SWING_CYCLES_ESTIMATE = 4
#: Pendulum half-swings the estimate of a point-to-point leg or a path run assumes.
HALF_SWINGS_ESTIMATE = 3
#: Longest duration of a leg of a point-to-point motion, s (the transcription's
#: bound on a segment, times the min-jerk and max-margin time factor).
MAX_LEG_SECONDS = 60.0 * 1.2
