"""The multibody Stewart platform: SDFormat generation, plant loading and readout.

- ``sdf_model``: writes ``models/*.sdf`` from the data files (``python -m``).
- ``model_data``: typed ``models/multibody.yaml``.
- ``plant``: parse into a MultibodyPlant, assemble at a pose, closure gaps.
- ``readout``: true limb lengths, rod-tip forces, pose (a LeafSystem).
- ``external_wrench``: an external load at a point of the platform (a LeafSystem).
- ``leg_statics``: the leg-weight term of ``G f`` (numpy only).
"""
