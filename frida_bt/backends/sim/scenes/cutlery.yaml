name: cutlery
description: fork, knife and spoon lying flat on the table (force-guarded descent picks)
objects:
  - {kind: fork}
  - {kind: knife}
  - {kind: spoon}
distractors: {count: [0, 1], kinds: [sponge]}
clutter: low
target: spoon
robot: table_stare
