"""Scenario files shipped with spft_drake (found through ``spft_drake.data_dir("diagrams")``)."""
