name: pour
description: a cup holding particles and a bowl to pour them into
objects:
  - {kind: cup, x: [0.08, 0.18], y: [-0.45, -0.35]}
  - {kind: bowl, x: [-0.15, -0.05], y: [-0.52, -0.40]}
particles: {count: 20, container: cup, radius: 0.006, mass: 0.002}
clutter: low
target: cup
