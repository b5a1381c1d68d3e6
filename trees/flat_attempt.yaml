tree: flat_attempt
description: >
  One force-guarded flat grasp (FRIDA's velocities: pre-grasp 0.3, ease-off 0.1, lift 0.2) from the averaged pose (FRIDA's pick_server flat
  path): pre-grasp 15 cm above, descend at GUARDED_DESCENT_SPEED until contact,
  (FRIDA's 16 s limit, on the run's clock), rise ease_off, close, check, lift back to the pre-grasp height and check
  again; an opening wider than 4 cm means the fingers stalled on the table.
  The sim gripper's fingers sweep down as they close: risen 0 or 1 cm after
  the fingertips touch the table they stall on it (87 / 51 mm open), risen 2 cm
  they grip a spoon handle (12.6 mm); FRIDA rose 4 mm.  An attempt that failed after reaching the pre-grasp lets go (back_off.yaml) and
  backs off to the pre-grasp before failing.
params:
  turn: {type: float, default: 0.0, min: -180.0, max: 180.0, doc: "turn of the pose about the vertical, deg"}
  pre_grasp: {type: float, default: 0.15, min: 0.05, max: 0.3, doc: "pre-grasp height above the pose, m"}
  max_descent: {type: float, default: 0.2, min: 0.05, max: 0.4, doc: "give up the descent after this, m"}
  ease_off: {type: float, default: 0.02, min: 0.0, max: 0.05, doc: "rise after the contact before closing, m"}
inputs: [flat_pose]
root:
  sequence:
    name: flat_attempt
    children:
      - move_above: {name: pre_grasp, offset: $pre_grasp, turn: $turn, velocity: 0.3}
      - selector:
          name: from_pre_grasp
          children:
            - sequence:
                name: take
                children:
                  - timeout:
                      name: descent_limit
                      seconds: 16.0
                      child:
                        guarded_descent: {speed: $GUARDED_DESCENT_SPEED, max_distance: $max_descent}
                  - lift: {name: ease_off, height: $ease_off, allow: [table], velocity: 0.1}
                  - close_gripper
                  - object_in_gripper: {name: holding, max_width: 0.04}
                  - lift: {height: $pre_grasp, allow: [table], velocity: 0.2}
                  - object_in_gripper: {name: still_holding, max_width: 0.04, code: GRASP_SLIPPED}
            - force_failure:
                name: back_off
                child:
                  sequence:
                    name: let_go_and_retreat
                    children:
                      - include: {name: let_go, tree: back_off.yaml}
                      - force_success:
                          name: retreat_if_free
                          child: {move_above: {name: retreat, offset: $pre_grasp, turn: $turn, planner: cartesian}}
