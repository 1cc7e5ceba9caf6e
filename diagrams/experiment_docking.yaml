# Docking over a grid of misalignments: `spft experiment docking`
# (spft_drake.experiments.docking). Each cell is a lateral misalignment and a
# tilt the operator brings the component to the bushings' entry with; each
# runs `seeds` docking runs (seed + k draws the directions and the tremor).
# SI units: m, rad.
scenario: docking.yaml

# 0 ... 10 mm across the insertion axis (the chamfers are 4 mm wide, the
# pins' tips are hemispheres of 8 mm radius), tilts 0, 0.25, 0.5 deg.
lateral: [0.0, 0.002, 0.004, 0.006, 0.008, 0.010]
angular: [0.0, 0.0044, 0.0087]
seeds: 3
seed: 100
# One calibration run of the docking scenario; every run starts from its model.
calibration: identified
success_target: 0.95

# --quick (what the tests run): one cell inside the capture range (no
# misalignment: the shortest run) and one outside, one seed, the design
# data's gravity model.
quick: |
  lateral: [0.0, 0.016]
  angular: [0.0]
  seeds: 1
  calibration: design
