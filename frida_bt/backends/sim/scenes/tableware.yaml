name: tableware
description: bowl, plate, mug and cup for place and pour tasks
objects:
  - {kind: plate, x: [-0.12, 0.12], y: [-0.56, -0.46]}
  - {kind: bowl}
  - {kind: mug}
  - {kind: cup}
clutter: medium
target: mug
