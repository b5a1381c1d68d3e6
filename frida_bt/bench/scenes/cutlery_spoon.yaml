# Bench scene: cutlery lying flat, the target among the other two;
# `frida-bt bench trees/pick.yaml object=spoon --scene <this file>`.
name: cutlery_spoon
description: fork, knife and spoon at seeded poses
objects:
  - {kind: spoon}
  - {kind: fork}
  - {kind: knife}
clutter: low
target: spoon
