"""The paper's experiments (sections 2.3.2, 4.1, 4.2) on the simulated station, and the report.

Modules:

- ``measure``: the measurement driver, ``measure_poses(scenario, poses, samples)``
  (drive the station through poses, log raw samples), and the step from raw
  samples to means, FK, ``G f`` and a calibration.
- ``known_load``, ``pose_count``, ``precision_map``: one experiment each
  (``run_*`` writes an output folder; ``markdown`` and ``headline_rows``
  write its report section).
- ``gravity_models`` (with ``gravity_models_noise``, ``_plots``, ``_report``): the
  paper's and the extended gravity model side by side on the same measurements,
  with what the noise limits.
- ``report``: ``spft report OUTDIR``, with the registry of section writers.
- ``scenario``: the scenario dataclasses and their loading and checks.
- ``statics``: what the legs' weight alone predicts (closed form).
- ``plots``, ``markdown``, ``outputs``, ``paper``: figures, Markdown helpers,
  output folders written whole, and the paper's numbers.
- ``cli``: the ``spft experiment ...`` and ``spft report`` commands.
"""
