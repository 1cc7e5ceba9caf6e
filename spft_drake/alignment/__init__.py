"""Closed-loop F/T-driven alignment: the scenario, the diagram and the main job.

- ``scenario``: ``AlignmentScenario`` loaded from ``diagrams/alignment.yaml``.
- ``builder``: ``build_alignment_diagram`` wires station + estimator chain +
  calibration run + controller (+ simulated operator, + Meshcat).
- ``simulate``: ``simulate(scenario, ...)`` runs calibration then alignment and
  writes the outputs (replay, plots, summary).
"""
