tree: manipulation
description: >
  FRIDA's ManipulationAction: dispatch on task_type to the pick, place and pour
  trees (a selector of branches, each opened by a static is_one_of check, so a
  failing branch's code is the run's failure).  pick_and_place passes pick's
  result to place through the blackboard key 'picked' (a visible remap), never
  through hidden node state; its pick is pick_to_place.yaml (top-down grasps
  first, held at the lift pose and raised 15 cm, no joint move to nav_pose or
  table_stare while holding: those turn a held can on its side and it pivots
  in the fingers), and its place looks from there.  A pick with then_place
  holds the same way, for a place sent later (serve manipulation's PICK).  A
  lone place takes the caller's pick_result or assumes a top-down hold.
params:
  task_type: {type: str, required: true, choices: [pick, place, pour, pick_and_place], doc: what to do}
  object: {type: str, default: "", doc: object to pick / pour from / place}
  bowl: {type: str, default: bowl, doc: pour target}
  object_already_grasped: {type: bool, default: false, doc: pour without picking first}
  prefer_closest: {type: bool, default: true, doc: place near the arm base}
  close_to: {type: str, default: "", doc: place near this object}
  side: {type: str, default: "", choices: ["", close, front, back, left, right], doc: side of close_to}
  then_place: {type: bool, default: false, doc: "pick: hold the object for a place that follows (pick_to_place.yaml: top-down first, raised, not back to nav_pose)"}
  scan_environment: {type: bool, default: false, doc: "pick: sweep the camera into the occupancy map first (FRIDA's goal field)"}
  look_here: {type: bool, default: false, doc: "place: look for a place from where the object is held before table_stare (FRIDA's skip_initial_pose)"}
outputs: [pick_result]
root:
  selector:
    name: manipulation
    children:
      - sequence:
          name: pick_task
          children:
            - is_one_of: {name: is_pick, value: $task_type, options: [pick]}
            - if:
                name: hold_for_place
                if: {is_true: {name: then_place, value: $then_place}}
                then:
                  include: {tree: pick_to_place.yaml, params: {object: $object, scan_environment: $scan_environment}}
                else:
                  include: {tree: pick.yaml, params: {object: $object, scan_environment: $scan_environment}}
      - sequence:
          name: place_task
          children:
            - is_one_of: {name: is_place, value: $task_type, options: [place]}
            - held_pick_result: {label: $object}
            - include:
                tree: place.yaml
                params: {prefer_closest: $prefer_closest, close_to: $close_to, side: $side, look_here: $look_here}
      - sequence:
          name: pour_task
          children:
            - is_one_of: {name: is_pour, value: $task_type, options: [pour]}
            - include:
                tree: pour.yaml
                params: {object: $object, bowl: $bowl, object_already_grasped: $object_already_grasped}
      - sequence:
          name: pick_and_place_task
          children:
            - is_one_of: {name: is_pick_and_place, value: $task_type, options: [pick_and_place]}
            - include: {tree: pick_to_place.yaml, params: {object: $object}, remap: {pick_result: picked}}
            - include:
                tree: place.yaml
                params: {prefer_closest: $prefer_closest, close_to: $close_to, side: $side, look_here: true}
                remap: {pick_result: picked}
            - held_pick_result: {label: $object, inputs: {given: picked}}
