"""The multibody Stewart platform: SDFormat generation, plant loading and readout.

- ``sdf_model``: writes ``models/*.sdf`` from the data files (``python -m``).
- ``model_data``: typed ``models/multibody.yaml``.
- ``plant``: parse into a MultibodyPlant, assemble at a pose, closure gaps.
- ``readout``: limb lengths, rod-tip forces and pose off the plant
  (``LegReadout``), and ``StewartPlantIO``, the station's one Python system:
  sampled limb sensors, on-demand truth, the external load.
- ``external_wrench``: an external load at a point of the platform (functions,
  and a LeafSystem for other plants).
- ``leg_statics``: the leg-weight term of ``G f`` (numpy only).
"""
