# What holds of restore_config.xml with the plugin's RestoreConfig (the explicit engine
# decides both; the symbolic engines do not translate plugin nodes: UNKNOWN).
description: Through the door slowly, then to the kitchen.
contracts: [restore_config.contracts.yaml]

properties:
  - name: normal_speed_to_kitchen
    description: The drive to the kitchen never runs in slow mode (RestoreConfig ended it).
    never: running(drive_kitchen) && slow

  - name: slow_until_kitchen
    description: The base stays slow until it is in the kitchen (false, the slow mode ends at the door).
    never: running(drive_kitchen) && !slow
