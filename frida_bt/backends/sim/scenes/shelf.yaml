name: shelf
description: a two-board shelf at the back of the table with objects on its middle board
shelf: {centre: [0.0, -0.68], size: [0.7, 0.3], levels: [0.02, 0.42, 0.80], height: 0.95}
area: {x: [-0.22, 0.22], y: [-0.45, -0.32]}
objects:
  - {kind: bottle, support: shelf, level: 1}
  - {kind: can, support: shelf, level: 1}
  - {kind: cup}
clutter: low
target: bottle
robot: front_stare
