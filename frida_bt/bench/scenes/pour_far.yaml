# Bench scene: the pour scene with the cup farther out, where a frontal (side) grasp is
# reachable: at the packaged scene's 0.35-0.45 m a horizontal pre-grasp 7 cm above the
# table folds link5 onto the arm base, and a top grasp cannot pour by turning joint6.
name: pour_far
description: a cup holding particles 0.50-0.58 m out and a bowl beside it
objects:
  - {kind: cup, x: [0.05, 0.15], y: [-0.58, -0.50]}
  - {kind: bowl, x: [-0.18, -0.08], y: [-0.50, -0.38]}
particles: {count: 20, container: cup, radius: 0.006, mass: 0.002}
clutter: low
target: cup
