"""Numeric core: plain numpy/scipy, no Drake import (docs/architecture.md, layer 1).

- ``geometry``: the platform as data (``load_platform``).
- ``kinematics``: inverse and forward kinematics, single and batch.
- ``wrench``: the screw matrix G and the leg wrench G f.
- ``gravity``: the gravity model, its identification and calibration files.
- ``precision``: the paper's section-3 accuracy and repeatability figures.
- ``intention``: idle / translate / rotate from a compensated wrench.
- ``chain``: the whole offline chain (FK + G f + compensation) per sample.
"""
