tree: pick_to_place
description: >
  Pick an object that a place follows, and hold it where the place can look
  from: top-down grasps first (a can held from the side pivots in the fingers
  when carried, and the camera then looks past the table), the arm kept at
  the lift pose instead of nav_pose (a joint move while holding turns the
  object in the hand), then raised 15 cm with its orientation kept, from where
  the eye-in-hand camera sees enough table for place's first look in most
  scenes (8 cm where 15 are out of reach; when both are refused the hold stays
  at the lift pose).  A
  failed pick leaves the arm in nav_pose, as pick does.
params:
  object: {type: str, required: true, doc: label of the object to pick}
  scan_environment: {type: bool, default: false, doc: sweep the camera into the occupancy map instead of clearing it}
outputs: [pick_result]
root:
  sequence:
    name: pick_to_place
    children:
      - include:
          tree: pick.yaml
          params: {object: $object, stay_lifted: true, first_config: top, scan_environment: $scan_environment}
      - force_success:
          name: raised_to_look
          child:
            selector:
              name: raise_either
              doc: 15 cm, or 8 cm where the straight line up leaves the arm's reach first
              children:
                - lift: {name: raise_to_look, height: 0.15}
                - lift: {name: raise_lower, height: 0.08}
