tree: grasp_attempt
description: >
  One ranked grasp candidate, as FRIDA's pick_server but with a pre-grasp and a
  straight descent: approach 10 cm back along the approach axis, descend in a
  line, close, check the fingers hold something, attach, lift SAFETY_HEIGHT and
  check again (the lift may touch the table the object stands on).  A failed attempt opens, detaches and backs off before failing,
  so the next candidate starts clear of the object.
inputs: [grasp, target]
root:
  selector:
    name: attempt
    children:
      - sequence:
          name: grasp
          children:
            - approach: {name: pre_grasp, offset: $APPROACH_DISTANCE}
            - move_to_grasp: {name: descend, planner: cartesian}
            - close_gripper
            - object_in_gripper: {name: holding}
            - attach_object
            - lift: {height: $SAFETY_HEIGHT, allow: [table]}
            - object_in_gripper: {name: still_holding, code: GRASP_SLIPPED}
      - force_failure:
          name: recover
          child:
            sequence:
              name: back_off
              children:
                - open_gripper
                - force_success:
                    name: detach_if_attached
                    child: detach_object
                - force_success:
                    child:
                      approach: {name: retreat, offset: $APPROACH_DISTANCE, planner: cartesian}
