# Surviving mutants of `make mutation` that change nothing a user could see, with the reason
# (.ci/mutation_report.py leaves them out of the score). One entry per mutant: its module, its
# change as the removed (-) and added (+) lines, stripped, and why it is equivalent. An entry
# that no survivor matches any more is reported, so that the list follows the code.

- module: spft_drake/systems/interactive_operator.py
  change: |
    - for name, p in zip(self._pivot_names, self._pivots, strict=True):
    + for name, p in zip(self._pivot_names, self._pivots, strict=None):
  reason: both lists are built together from one dict in __init__, so they always have the same length
- module: spft_drake/systems/interactive_operator.py
  change: |
    - for name, p in zip(self._pivot_names, self._pivots, strict=True):
    + for name, p in zip(self._pivot_names, self._pivots, ):
  reason: both lists are built together from one dict in __init__, so they always have the same length
- module: spft_drake/systems/interactive_operator.py
  change: |
    - for name, p in zip(self._pivot_names, self._pivots, strict=True):
    + for name, p in zip(self._pivot_names, self._pivots, strict=False):
  reason: both lists are built together from one dict in __init__, so they always have the same length
- module: spft_drake/systems/interactive_operator.py
  change: |
    - a = np.zeros(4)
    + a = np.zeros(5)
  reason: only the first four axes are filled (n = min(len(axes), 4)) and read; a fifth zero is never used
