name: clutter
description: many objects close together
objects:
  - {kind: bottle}
  - {kind: can}
  - {kind: cup}
  - {kind: mug}
  - {kind: spoon}
distractors: {count: [2, 3], kinds: [apple, juice_box, sponge]}
clutter: high
target: can
