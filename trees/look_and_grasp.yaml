tree: look_and_grasp
description: >
  One perception round of pick: from table_stare detect and cluster the object
  (detect_attempts tries), put a fresh planning scene from this cluster (the
  previous round's primitives are removed: a failed attempt may have moved the
  object or its neighbours), open, then try the ranked grasps of each approach
  config (grasp_config.yaml, which gets max_grasps and grasp_budget by
  inherit) in the order first_config names: frontal first (FRIDA's order) and
  then top-down, or top-down first and then frontal; frontal grasps only for
  tall objects (grasp_config.yaml).  An object at most 4 cm high gets the low
  config after the top one (low_grasps.yaml): top-down grasps of a step or
  ridge of a slab wider than the opening, whose short walls the top config refuses.  An attempt that
  records OBJECT_DISTURBED (grasp_attempt.yaml) stops the walk: the guard fails
  with GUARD_FAILED, so pick can look again instead of trying stale candidates.
params:
  object: {type: str, required: true, doc: label of the object to pick}
  detect_attempts: {type: int, default: 3, min: 1, max: 10, doc: detect-and-cluster tries}
  max_grasps: {type: int, default: 5, min: 1, max: 20, doc: grasp candidates tried per approach config}
  grasp_budget: {type: float, default: 120.0, min: 1.0, doc: sim seconds for the candidates of one config}
  first_config: {type: str, default: frontal, choices: [frontal, top], doc: "approach config tried first (top: the other is the fallback)"}
root:
  sequence:
    name: look
    children:
      - move_joints: {name: table_stare, pose: table_stare}
      - retry:
          name: find_object
          attempts: $detect_attempts
          child:
            sequence:
              name: detect_and_cluster
              children:
                - detect: {label: $object}
                - cluster_object
      - remove_collision_objects: {name: forget_scene}
      - add_collision_objects
      - open_gripper
      - guard:
          name: undisturbed
          when: {invert: {name: not_disturbed, child: {failure_is: {name: disturbed, codes: [OBJECT_DISTURBED]}}}}
          child:
            switch:
              name: grasp_configs
              value: $first_config
              cases:
                frontal:
                  selector:
                    name: frontal_first
                    children:
                      - include: {name: frontal_grasps, tree: grasp_config.yaml, params: {config: frontal}, inherit: true}
                      - include: {name: top_grasps, tree: grasp_config.yaml, params: {config: top}, inherit: true}
                      - include: {name: low_grasps, tree: low_grasps.yaml, inherit: true}
                top:
                  selector:
                    name: top_first
                    children:
                      - include: {name: top_grasps_first, tree: grasp_config.yaml, params: {config: top}, inherit: true}
                      # frontal (at least 6 cm high) and low (at most 4 cm) exclude each other: either is next
                      - selector:
                          name: after_top
                          children:
                            - include: {name: frontal_grasps_after, tree: grasp_config.yaml, params: {config: frontal}, inherit: true}
                            - include: {name: low_grasps_after, tree: low_grasps.yaml, inherit: true}
