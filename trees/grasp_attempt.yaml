tree: grasp_attempt
description: >
  One ranked grasp candidate, as FRIDA's pick_server but with a pre-grasp and a
  straight descent: approach 10 cm back along the approach axis, descend in a
  line, close, check the fingers hold something, attach, lift SAFETY_HEIGHT and
  check again (the lift may touch the table the object stands on).  An attempt
  that failed after reaching the pre-grasp lets go (back_off.yaml: open, detach
  what is attached) and retreats to the pre-grasp before failing, so the next
  candidate starts clear; an attempt stopped by a collision or that lost the
  lifted object fails last with OBJECT_DISTURBED (the object may have moved:
  its cluster is stale).  So does one whose fingers shut on nothing
  (GRASP_FAILED at holding: no contact was recorded) when, looked at again from
  table_stare, the object is no longer where it was detected, or is gone.
inputs: [grasp, target]
root:
  selector:
    name: attempt
    children:
      - sequence:
          name: grasp
          children:
            - approach: {name: pre_grasp, offset: $APPROACH_DISTANCE, velocity: 0.5}
            - selector:
                name: from_pre_grasp
                children:
                  - sequence:
                      name: take
                      children:
                        - move_to_grasp: {name: descend, planner: cartesian}
                        - close_gripper
                        - object_in_gripper: {name: holding}
                        - attach_object
                        - lift: {height: $SAFETY_HEIGHT, allow: [table]}
                        - object_in_gripper: {name: still_holding, code: GRASP_SLIPPED}
                  - force_failure:
                      name: back_off
                      child:
                        sequence:
                          name: let_go_and_retreat
                          children:
                            - include: {name: let_go, tree: back_off.yaml}
                            - force_success:
                                name: retreat_if_free
                                child: {approach: {name: retreat, offset: $APPROACH_DISTANCE, planner: cartesian}}
      - force_failure:
          name: recover
          child:
            sequence:
              name: scene_checks
              children:
                - scene_undisturbed
                # fingers that closed without holding it recorded no contact, yet the approach may have pushed or tipped
                # the object (or it was falling): look from where it was detected, and compare
                - selector:
                    name: seen_in_place
                    children:
                      - invert: {name: not_missed, child: {failure_is: {name: missed, codes: [GRASP_FAILED], at: [holding]}}}
                      - sequence:
                          name: look_again
                          children:
                            - move_joints: {name: look_pose, pose: table_stare}
                            - selector:
                                name: still_there
                                children:
                                  - object_unmoved
                                  - sequence:
                                      name: gone
                                      children:
                                        - failure_is: {name: not_seen, codes: [OBJECT_NOT_FOUND]}
                                        - fail_with: {name: object_gone, code: OBJECT_DISTURBED, message: "the object is no longer seen: it moved or fell"}
