# The cell's machine links, laid over a cooperative scenario
# (CooperativeRunScenario.hardware and .drivers, spft_drake/hardware/config.py):
#
#   spft cooperative --hardware                  # the cell's diagram on its machines
#   spft cooperative --hardware --in-process     # the same, the simulated cell playing the machines
#
# `--hardware` applies this file; `--drivers FILE` applies another (your
# cell's). One driver per platform, in the cell's order (cell.platforms), each
# on its own channels. Everything else comes from the cooperative scenario,
# unchanged. SI units: s, m, N. docs/cooperative.md.

hardware: true

drivers:
  - # left: Drake's DrakeLcmParams; LCM's default multicast bus, kept on this
    # host (ttl=0). A machine on the network needs ttl=1 and a route.
    lcm:
      lcm_url: "udpm://239.255.76.67:7667?ttl=0"
    status_channel: LEFT_STATUS      # spft_lcm.stewart_status, machine -> diagram (1 kHz)
    command_channel: LEFT_COMMAND    # spft_lcm.stewart_command, diagram -> machine (1 kHz)
    # The watchdog and the fake hardware's settings are
    # diagrams/alignment_hardware.yaml's (StewartDriverConfig's defaults).
  - # right
    lcm:
      lcm_url: "udpm://239.255.76.67:7667?ttl=0"
    status_channel: RIGHT_STATUS
    command_channel: RIGHT_COMMAND
