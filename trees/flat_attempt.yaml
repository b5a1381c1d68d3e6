tree: flat_attempt
description: >
  One force-guarded flat grasp from the averaged pose (FRIDA's pick_server flat
  path): pre-grasp 15 cm above, descend at GUARDED_DESCENT_SPEED until contact,
  (FRIDA's 16 s limit, on the run's clock), ease off 4 mm, close, check, lift back to the pre-grasp height and check
  again.  On failure open and back off to the pre-grasp before failing.
params:
  turn: {type: float, default: 0.0, min: -180.0, max: 180.0, doc: "turn of the pose about the vertical, deg"}
  pre_grasp: {type: float, default: 0.15, min: 0.05, max: 0.3, doc: "pre-grasp height above the pose, m"}
  max_descent: {type: float, default: 0.2, min: 0.05, max: 0.4, doc: "give up the descent after this, m"}
inputs: [flat_pose]
root:
  selector:
    name: flat_attempt
    children:
      - sequence:
          name: flat_grasp
          children:
            - move_above: {name: pre_grasp, offset: $pre_grasp, turn: $turn}
            - timeout:
                name: descent_limit
                seconds: 16.0
                child:
                  guarded_descent: {speed: $GUARDED_DESCENT_SPEED, max_distance: $max_descent}
            - lift: {name: ease_off, height: 0.004, allow: [table]}
            - close_gripper
            - object_in_gripper: {name: holding}
            - lift: {height: $pre_grasp, allow: [table]}
            - object_in_gripper: {name: still_holding, code: GRASP_SLIPPED}
      - force_failure:
          name: recover
          child:
            sequence:
              name: back_off
              children:
                - open_gripper
                - force_success:
                    child:
                      move_above: {name: retreat, offset: $pre_grasp, turn: $turn, planner: cartesian}
