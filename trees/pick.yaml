tree: pick
description: >
  Pick an object from the table (FRIDA's manipulation_core PICK, PickManager and
  pick_server).  Cutlery takes the flat-grasp path (cutlery.yaml); anything else
  is looked at from table_stare (look_and_grasp.yaml): detected and clustered
  (3 tries), its primitives go into the planning scene, and ranked grasps are
  tried in order, frontal first for tall objects, then top-down.  When every
  candidate of that look failed (or none was found), or an attempt was stopped
  by a collision or lost the lifted object (OBJECT_DISTURBED: its cluster is
  stale), one second look re-perceives the object and tries the grasps of the
  fresh cluster (two perception rounds at most; a detection failure gets no
  second look).  With scan_environment the camera sweeps the scene into the
  occupancy map first (FRIDA cleared it or, for shelves, kept a stale one).  A failure leaves the arm in nav_pose with the failure's code; a pick that
  got its object but could not return to nav_pose fails with NOT_RETURNED, holding
  the object, with pick_result kept.
params:
  object: {type: str, required: true, doc: label of the object to pick}
  detect_attempts: {type: int, default: 3, min: 1, max: 10, doc: detect-and-cluster tries}
  max_grasps: {type: int, default: 5, min: 1, max: 20, doc: grasp candidates tried per approach config}
  grasp_budget: {type: float, default: 120.0, min: 1.0, doc: sim seconds for the candidates of one config}
  return_attempts: {type: int, default: 5, min: 1, max: 10, doc: tries to return to nav_pose}
  first_config: {type: str, default: frontal, choices: [frontal, top], doc: "approach config tried first: top for a pick that will place (a can held from the side pivots in the fingers when carried, and the camera then looks past the table)"}
  stay_lifted: {type: bool, default: false, doc: "stay at the lift pose instead of nav_pose (pour: the way to nav_pose tilts a held container)"}
  scan_environment: {type: bool, default: false, doc: sweep the camera into the occupancy map instead of clearing it}
outputs: [pick_result]
root:
  sequence:
    name: pick
    children:
      - clear_scene
      - selector:
          name: occupancy
          children:
            - sequence:
                name: scan
                children:
                  - is_true: {value: $scan_environment}
                  - scan_environment
            - clear_octomap
      - selector:
          name: pick_or_recover
          children:
            - if:
                name: cutlery_or_gpd
                if: {is_one_of: {name: is_cutlery, value: $object, options: $CUTLERY_NAMES}}
                then:
                  include: {name: cutlery, tree: cutlery.yaml, params: {object: $object}}
                else:
                  sequence:
                    name: gpd_pick
                    children:
                      - selector:
                          name: looks
                          children:
                            - include: {name: first_look, tree: look_and_grasp.yaml, inherit: true}
                            - sequence:
                                name: re_perceive
                                children:
                                  # the first look found the object but not a grasp: every candidate failed or its
                                  # budget ran out (CANDIDATES_EXHAUSTED, TIMEOUT), none was generated (NO_GRASP), or an
                                  # attempt disturbed the object and the undisturbed guard stopped the walk (GUARD_FAILED)
                                  - failure_is: {name: grasping_failed, codes: [CANDIDATES_EXHAUSTED, TIMEOUT, NO_GRASP, GUARD_FAILED]}
                                  - include: {name: second_look, tree: look_and_grasp.yaml, inherit: true}
                      - make_pick_result
                      - selector:
                          name: stay_or_return
                          children:
                            - is_true: {name: stay_lifted, value: $stay_lifted}
                            - include: {name: return, tree: return_to.yaml, params: {pose: nav_pose, attempts: $return_attempts}}
                            - fail_with: {name: not_returned, code: NOT_RETURNED, message: "the arm did not reach nav_pose; the object is still held"}
            - force_failure:
                name: on_failure
                child:
                  sequence:
                    name: safe_pose
                    children:
                      # A pick that did not return holds its object: keep it held, and the failure NOT_RETURNED.
                      - invert: {name: not_after_return, child: {failure_is: {codes: [NOT_RETURNED]}}}
                      - remove_collision_objects: {include_attached: true}
                      - include: {name: to_nav_pose, tree: return_to.yaml, params: {pose: nav_pose, attempts: $return_attempts}}
