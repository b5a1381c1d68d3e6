# Bench scene: the bottle among 3 to 6 distractors (other graspable objects too), medium clutter;
# `frida-bt bench trees/pick.yaml object=bottle --scene <this file>`.
name: pick_distractors
description: a bottle among 3-6 distractors at seeded poses
objects:
  - {kind: bottle}
distractors: {count: [3, 6], kinds: [apple, juice_box, sponge, can, cup, mug]}
clutter: medium
target: bottle
