"""Drake LeafSystems, each a thin wrapper over ``spft_drake.core`` (docs/architecture.md, layer 2).

The estimator chain, reading only the station port contract
(``limb_lengths_measured``, ``limb_forces_measured``):

- ``forward_kinematics``: limb lengths -> pose ``X_BP`` and ``fk_status``.
- ``wrench_estimation``: ``X_BP`` + limb forces -> ``raw_wrench`` (G f).
- ``gravity_compensation``: ``raw_wrench`` + ``X_BP`` -> ``external_wrench``,
  with the gravity model (w, C) held in the Context.
- ``intention_recognition``: ``external_wrench`` -> ``intention``
  (idle / translate / rotate, direction, magnitude, excess), debounced.

The controller, the safety layer and the operators read the same contract
(``spft_drake.stations.contract``); the simulated sensors are the station's
(``spft_drake.stations.limb_sensors``), the Meshcat drawings in
``spft_drake.visualization``.

Import from the modules themselves; this package imports nothing.
"""
