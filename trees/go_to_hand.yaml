tree: go_to_hand
description: >
  Offer the gripper to a person's hand (FRIDA's GoToHand): stand off from the
  hand point with a horizontal approach toward it, trying stand-off directions
  around the robot side until one is reachable.
params:
  point: {type: "list[float]", default: [0.0, -0.5, 0.35], doc: "hand point x y z in link_base, m"}
  offset: {type: float, default: 0.1, min: 0.0, max: 0.5, doc: "stand-off from the hand, m"}
root:
  sequence:
    name: go_to_hand
    children:
      - set_point: {xyz: $point}
      - selector:
          name: reach_hand
          children:
            - go_to_hand: {name: straight, offset: $offset, angle: 0.0}
            - go_to_hand: {name: left_20, offset: $offset, angle: 20.0}
            - go_to_hand: {name: right_20, offset: $offset, angle: -20.0}
            - go_to_hand: {name: left_45, offset: $offset, angle: 45.0}
            - go_to_hand: {name: right_45, offset: $offset, angle: -45.0}
            - go_to_hand: {name: left_90, offset: $offset, angle: 90.0}
