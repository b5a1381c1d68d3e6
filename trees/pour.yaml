tree: pour
description: >
  Pour from a container into a bowl (FRIDA's PourManager and pour_server): detect
  and cluster the bowl from table_stare first, then pick the container unless it
  is already held, staying at the lift pose (joint moves to nav_pose or
  table_stare tilt a held container: in the sim every particle left the cup on
  the way).  Then rank the ways to hold the container with its lip over the
  bowl (turns of the hold about the vertical, both lip sides; the container's
  radius and height and its place in the hand from its cluster and the grasp)
  and take the first the arm reaches: go there upright, tilt about the lip,
  hold, right it again.  The container must still be in the gripper after the
  pour; then return to table_stare.  Unlike FRIDA a failed pour fails the tree.
params:
  object: {type: str, required: true, doc: container to pour from}
  bowl: {type: str, default: bowl, doc: label of the bowl to pour into}
  object_already_grasped: {type: bool, default: false, doc: the container is already in the gripper}
  hold: {type: float, default: 2.0, min: 0.0, max: 30.0, doc: seconds tilted}
  tilt: {type: float, default: 126.05071492878112, min: 17.2, max: 177.6, doc: "tilt about the lip, deg (the default is 2.2 rad)"}
  tilt_velocity: {type: float, default: 0.3, min: 0.01, max: 1.0, doc: "velocity scaling of the tilt, 0..1"}
  clearance: {type: float, default: 0.04, min: 0.0, max: 0.3, doc: "upright container's bottom above the bowl rim, m"}
  lip_offset: {type: float, default: 0.0, min: -0.1, max: 0.1, doc: "lip past the bowl centre toward the pour, m"}
outputs: [pick_result]
root:
  sequence:
    name: pour
    children:
      - move_joints: {name: table_stare, pose: table_stare, velocity: 0.3}
      - retry:
          name: find_bowl
          attempts: 3
          child:
            sequence:
              name: detect_and_cluster_bowl
              children:
                - detect: {label: $bowl, outputs: {target: bowl}}
                - cluster_object: {inputs: {target: bowl}, outputs: {cluster: bowl_cluster}}
      - selector:
          name: get_container
          children:
            - sequence:
                name: already_held
                children:
                  - is_true: {value: $object_already_grasped}
                  - held_pick_result: {label: $object}
            - include: {tree: pick.yaml, params: {object: $object, stay_lifted: true}}
      - pour_plans: {clearance: $clearance, lip_offset: $lip_offset}
      - try_each:
          name: pour_poses
          candidates: pour_plans
          item: pour_plan
          max: 16
          budget: 180.0
          child:
            sequence:
              name: pour_attempt
              children:
                - selector:
                    name: carry
                    doc: >
                      straight lines up, across and down; where a line is blocked, a plan
                      that keeps the container within 10 deg of upright
                    children:
                      - move_above_bowl: {name: carry_straight}
                      - move_above_bowl: {name: carry_planned, planner: RRTConnect, max_tilt: 10.0}
                - pour: {hold: $hold, tilt: $tilt, velocity: $tilt_velocity}
      - selector:
          name: held_or_let_go
          children:
            - object_in_gripper: {name: still_held, code: GRASP_SLIPPED}
            - force_failure:
                name: let_go
                doc: the container slipped during the pour; the pour fails on the slip, with the hand open and nothing attached
                child:
                  sequence:
                    name: open_and_detach
                    children:
                      - open_gripper: {name: open_after_slip}
                      - force_success: {child: {include: {name: released, tree: detach_or_remove.yaml}}}
      - force_success:
          name: return
          child: {include: {name: back_to_table_stare, tree: return_to.yaml, params: {pose: table_stare, attempts: 5}}}
