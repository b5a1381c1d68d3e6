# The default scene: three graspable objects and a few distractors on the table.
name: default
description: bottle, can and cup on the table in front of the arm, plus distractors
objects:
  - {kind: bottle}
  - {kind: can}
  - {kind: cup}
distractors: {count: [1, 2], kinds: [apple, juice_box, sponge]}
clutter: low
target: bottle
