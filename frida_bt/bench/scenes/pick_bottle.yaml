# Bench scene: one bottle alone on the table at a seeded position (the default reachable
# area) and yaw; `frida-bt bench trees/pick.yaml object=bottle --scene <this file>`.
name: pick_bottle
description: a single bottle at a random pose in reach
objects:
  - {kind: bottle}
clutter: low
target: bottle
