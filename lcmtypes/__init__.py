"""LCM message definitions shipped with spft_drake (``spft_drake.data_dir("lcmtypes")``)."""
