# Bench scene: cutlery lying flat, the target among the other two;
# `frida-bt bench trees/pick.yaml object=spoon --scene <this file>`.  Medium clutter: three
# long items at low clutter (5 cm between covering circles) cannot be laid out for every seed.
name: cutlery_spoon
description: fork, knife and spoon at seeded poses
objects:
  - {kind: spoon}
  - {kind: fork}
  - {kind: knife}
clutter: medium
target: spoon
