# The machine link, laid over an alignment scenario (AlignmentScenario.hardware
# and .driver, spft_drake/hardware/config.py):
#
#   spft fake-hardware diagrams/alignment.yaml          # terminal 1: the simulated machine
#   spft simulate diagrams/alignment.yaml --hardware    # terminal 2: the same diagram, on it
#
# `--hardware` (and `spft fake-hardware`) apply this file; `--driver FILE`
# applies another (your machine's). Everything else comes from the alignment
# scenario, unchanged. SI units: s, m, N. docs/hardware.md.

hardware: true

driver:
  # Drake's DrakeLcmParams. LCM's default multicast bus, kept on this host
  # (ttl=0); a machine on the network needs ttl=1 and a route, e.g.
  # udpm://239.255.76.67:7667?ttl=1. memq:// is one process only (tests).
  lcm:
    lcm_url: "udpm://239.255.76.67:7667?ttl=0"
    channel_suffix: ""
  status_channel: SPFT_STATUS      # spft_lcm.stewart_status, machine -> diagram, every sensor sample (1 kHz)
  command_channel: SPFT_COMMAND    # spft_lcm.stewart_command, diagram -> machine, every command period (1 kHz)
  watchdog:
    # Stale once no new status for this long: three periods at 1 kHz.
    max_status_age: 0.003
    # Statuses that may go unseen between two the watchdog reads: the
    # subscriber keeps only the newest, and a lagging diagram gets two or
    # three at once. 2: as many as fit in max_status_age; 0: strict.
    max_sequence_skip: 2
    # A limb flagged so is a fault: protective stop.
    stop_on_limb_flags: [fault, saturated]
    # Start-up: the link counts once statuses have been fresh this long
    # (until then the readings are NaN and nothing moves).
    settle_time: 0.1
  fake_hardware:
    # The fake machine holds position when no new command has come for this
    # long, or while commands say enable: false.
    command_timeout: 0.003
    load_cell_range: 20000.0
