# Two platforms, one component: the internal wrench placement errors leave,
# with and without the internal-wrench loop: `spft experiment cooperative`
# (spft_drake.experiments.cooperative). SI units: m, rad.
scenario: cooperative.yaml
# The second platform's base, or its fixture, is off by each error along (about)
# each axis in turn: 0.25 and 0.5 mm, 0.01 and 0.02 deg.
platform: 1
translation_errors: [0.00025, 0.0005]
angle_errors: [0.000175, 0.00035]
kinds: [base, fixture]
# And errors of all six at once, drawn within the largest of each.
random_cases: 4
seed: 7
# Each case held still this long, loop off and on, before the internal wrench is read.
hold_time: 1.5
# Then the scenario's alignment by hand, loop off and on.
alignment: true

# --quick (what the tests run): one error along x and about z, the base only,
# no random case, no alignment.
quick: |
  translation_errors: [0.0005]
  angle_errors: [0.00035]
  kinds: [base]
  random_cases: 0
  alignment: false
