tree: hand_over
description: >
  Pick an object and hand it to a person: frida's packaged pick, then its
  go_to_hand toward the hand point, then open and detach so the person holds
  it (my_robot's own release step, release.yaml, beside this file).
params:
  object: {type: str, required: true, doc: label of the object to hand over}
  hand: {type: "list[float]", default: [0.0, -0.5, 0.35], doc: "hand point x y z in link_base, m"}
outputs: [pick_result]
root:
  sequence:
    name: hand_over
    children:
      - include: {name: pick, tree: frida:pick.yaml, params: {object: $object}}
      - include: {name: offer, tree: frida:go_to_hand.yaml, params: {point: $hand}}
      - include: {tree: release.yaml}
