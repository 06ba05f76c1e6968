"""Export: a plan into the files a controller plays.

Winch angles, the CSV and its sidecar (:mod:`.export`), the CSV's winch
columns as one ROS 2 JointTrajectory (:mod:`.ros2`) and a problem file
planned into its CSV, sidecar and picture (:mod:`.planfiles`).  It may
import every layer below the command line but the studies.
"""
