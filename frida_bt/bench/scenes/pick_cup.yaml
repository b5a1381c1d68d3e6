# Bench scene: one cup alone on the table at a seeded position (the default reachable
# area) and yaw; `frida-bt bench trees/pick.yaml object=cup --scene <this file>`.
name: pick_cup
description: a single cup at a random pose in reach
objects:
  - {kind: cup}
clutter: low
target: cup
