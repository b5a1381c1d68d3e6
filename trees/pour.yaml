tree: pour
description: >
  Pour from a container into a bowl (FRIDA's PourManager and pour_server): detect
  and cluster the bowl from table_stare first, then pick the container unless it
  is already held, staying at the lift pose (joint moves to nav_pose or
  table_stare tilt a held container: in the sim every particle left the cup on
  the way), hold the container over the bowl, tilt the wrist toward the bowl,
  hold, right it again, and return to table_stare.  Unlike FRIDA a failed pour
  fails the tree.
params:
  object: {type: str, required: true, doc: container to pour from}
  bowl: {type: str, default: bowl, doc: label of the bowl to pour into}
  object_already_grasped: {type: bool, default: false, doc: the container is already in the gripper}
  hold: {type: float, default: 2.0, min: 0.0, max: 30.0, doc: seconds tilted}
  pour_height: {type: float, default: 0.15, min: 0.0, max: 0.5, doc: "grasp frame above the bowl rim while pouring, m"}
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
      - move_above_bowl: {height: $pour_height}
      - timeout:
          name: pour_limit
          seconds: 120.0
          child:
            pour: {hold: $hold}
      - force_success:
          name: return
          child:
            retry:
              attempts: 5
              child:
                move_joints: {name: back_to_table_stare, pose: table_stare, velocity: 0.5}
