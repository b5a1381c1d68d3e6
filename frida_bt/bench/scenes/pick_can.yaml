# Bench scene: one can alone on the table at a seeded position (the default reachable
# area) and yaw; `frida-bt bench trees/pick.yaml object=can --scene <this file>`.
name: pick_can
description: a single can at a random pose in reach
objects:
  - {kind: can}
clutter: low
target: can
