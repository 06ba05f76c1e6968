# A design study of the Sec. 7 robot (problems/p2p_single_sec7.yaml): how
# does the platform's size and the payload change the swing to 0.7 m and
# back?  3 platform radii x 4 masses = 12 cases.
#
#   planner sweep docs/studies/radius_mass_sec7.yaml -o out/radius_mass.csv --plot out/radius_mass.png
base: ../../problems/p2p_single_sec7.yaml      # relative to this file
vary:
  robot.layout.platform_radius: [0.85, 0.9, 1.0]   # m (above 0.8: half the frame side)
  robot.mass: {from: 1.0, to: 4.0, num: 4}         # kg: 1, 2, 3, 4
