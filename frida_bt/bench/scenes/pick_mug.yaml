# Bench scene: one mug alone on the table at a seeded position (the default reachable
# area) and yaw; `frida-bt bench trees/pick.yaml object=mug --scene <this file>`.
name: pick_mug
description: a single mug at a random pose in reach
objects:
  - {kind: mug}
clutter: low
target: mug
