tree: cutlery
description: >
  Pick cutlery (FRIDA's flat path): look from cutlery_stare, average at least
  10 flat-grasp estimates on the handle, then try the pose and the pose turned
  180 degrees about the vertical: pre-grasp above, force-guarded descent, rise
  ease_off, close, check, lift back to the pre-grasp height (flat_attempt.yaml).
params:
  object: {type: str, required: true, doc: "fork, knife, spoon or cutlery"}
  samples: {type: int, default: 10, min: 10, max: 100, doc: flat-grasp estimates averaged}
  estimate_attempts: {type: int, default: 3, min: 1, max: 10, doc: tries of the estimator}
  ease_off: {type: float, default: 0.02, min: 0.0, max: 0.05, doc: "rise after the contact before closing, m"}
outputs: [pick_result]
root:
  sequence:
    name: cutlery_pick
    children:
      - open_gripper
      - move_joints: {name: cutlery_stare, pose: cutlery_stare, velocity: 0.75}
      - retry:
          name: estimate
          attempts: $estimate_attempts
          child:
            flat_grasp: {label: $object, samples: $samples}
      - selector:
          name: flat_attempts
          children:
            - include: {name: as_estimated, tree: flat_attempt.yaml, params: {turn: 0.0, ease_off: $ease_off}}
            - include: {name: turned_180, tree: flat_attempt.yaml, params: {turn: 180.0, ease_off: $ease_off}}
      - make_flat_pick_result: {label: $object}
