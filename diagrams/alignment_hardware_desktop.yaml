# The machine link for trying the swap with the fake hardware on a desktop
# computer (never for a machine):
#
#   spft fake-hardware diagrams/alignment.yaml --driver diagrams/alignment_hardware_desktop.yaml
#   spft simulate diagrams/alignment.yaml --hardware --driver diagrams/alignment_hardware_desktop.yaml
#
# Two 1 kHz Python processes paced to the wall clock by an ordinary OS are
# late by several milliseconds now and then (more so on a busy computer): a
# status 5 ms late is stale to the machine's 3 ms watchdog and stops the
# controller. Here the watchdog and the fake machine wait 20 ms. The bus,
# channels and flags are the defaults of diagrams/alignment_hardware.yaml.

hardware: true

driver:
  watchdog:
    max_status_age: 0.02
    max_sequence_skip: 20
  fake_hardware:
    command_timeout: 0.02
