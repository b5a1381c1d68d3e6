# my_robot's kitchen: a bottle and a cup on the table, one distractor; the layout is seeded.
name: kitchen
description: a bottle and a cup in reach, with one distractor
objects:
  - {kind: bottle}
  - {kind: cup}
distractors: {count: 1, kinds: [apple, sponge]}
clutter: low
target: bottle
