tree: place
description: >
  Place the held object on the table (FRIDA's PlaceManager and place_server):
  look from table_stare (or first from where the object is held, look_here),
  find the plane, rank free points with the heatmap (prefer_closest, close_to
  an object, on a side of it - never dropped, unlike FRIDA), try the points in
  order until one is reached (above it, then down, lowest height first), set
  the object down with a force-guarded descent until it touches the surface
  (the planned 'down' stops short of the padded table), open, detach, retreat
  up, return to table_stare, and check the object rests on the table by
  re-detecting it from there (from the retreat pose an eye-in-hand camera that
  placed with a side grasp looks past it).
params:
  prefer_closest: {type: bool, default: true, doc: favour points near the arm base}
  close_to: {type: str, default: "", doc: "label of an object to place near ('' = none)"}
  side: {type: str, default: "", choices: ["", close, front, back, left, right], doc: side of close_to}
  max_points: {type: int, default: 6, min: 1, max: 20, doc: "place points tried (the heatmap ranks them for the object's footprint, not the hand's: all of the first three can put the hand on one tall neighbour)"}
  budget: {type: float, default: 60.0, min: 1.0, doc: sim seconds for trying place points}
  return_attempts: {type: int, default: 5, min: 1, max: 10, doc: tries to return to table_stare}
  look_here: {type: bool, default: false, doc: "look for a place from the holding pose before table_stare (a joint move to table_stare turns a held can on its side, and it pivots in the fingers)"}
  object_radius: {type: float, default: 0.04, min: 0.0, doc: "footprint radius of the held object, m (the heatmap keeps its clearance beyond it)"}
inputs: [pick_result]
root:
  sequence:
    name: place
    children:
      - selector:
          name: find_place
          children:
            - sequence:
                name: look_here
                children:
                  - is_true: {name: may_look_here, value: $look_here}
                  - is_one_of: {name: nothing_to_find, value: $close_to, options: [""]}
                  - place_perception: {name: perceive_here}
                  - heatmap_place:
                      name: heatmap_here
                      prefer_closest: $prefer_closest
                      max_candidates: $max_points
                      object_radius: $object_radius
            - sequence:
                name: look_from_table_stare
                children:
                  - move_joints: {name: table_stare, pose: table_stare, velocity: 0.3}
                  - selector:
                      name: close_to_object
                      children:
                        - is_one_of: {name: no_close_to, value: $close_to, options: [""]}
                        - retry:
                            name: find_close_to
                            attempts: 5
                            child:
                              detect: {label: $close_to, outputs: {target: close_target}}
                  - place_perception
                  - heatmap_place:
                      prefer_closest: $prefer_closest
                      close_to: $close_to
                      side: $side
                      max_candidates: $max_points
                      object_radius: $object_radius
      - try_each:
          name: place_points
          candidates: place_points
          item: place_point
          max: $max_points
          budget: $budget
          exhausted_code: NO_PLACE_POINT
          child:
            sequence:
              name: reach_place
              children:
                - snap_to_plane
                - selector:
                    name: above_place
                    doc: >
                      carried level first (a swing of the hand midway pivots a can held
                      above its centre of mass in the fingers), then within 35 deg, and a
                      free plan only when neither path is found
                    children:
                      - move_to_place: {name: above_place_level, above: 0.10, max_tilt: 15.0}
                      - move_to_place: {name: above_place_tilted, above: 0.10, max_tilt: 35.0}
                      - move_to_place: {name: above_place_free, above: 0.10}
                - selector:
                    name: descend
                    doc: >
                      to 2 cm over the surface: at 1 cm the held object's padded box met the
                      padded table and the line was refused in 198 of 200 runs; set_down does
                      the rest
                    children:
                      - move_to_place: {name: down, planner: cartesian, clearance: 0.02}
                      - move_to_place: {name: down_5cm, above: 0.05, planner: cartesian}
      - guarded_descent: {name: set_down, max_distance: 0.08, require_contact: false, beyond_expected: 0.01}
      - open_gripper
      - force_success:
          name: detach_if_attached
          doc: a flat (cutlery) pick or an assumed hold attached nothing
          child: {include: {name: released, tree: detach_or_remove.yaml}}
      - force_success:
          name: retreat_up
          doc: >
            the object is released already: when no straight retreat is free
            (the open fingers next to the table), the planned return below
            still leaves, and object_on_table judges the place
          child:
            selector:
              name: retreat_either
              children:
                - lift: {name: retreat, height: 0.10, allow_held: true}
                - lift: {name: retreat_off_table, height: 0.10, allow_held: true, allow: [table]}
      - force_success:
          name: return
          child: {include: {name: back_to_table_stare, tree: return_to.yaml, params: {pose: table_stare, attempts: $return_attempts}}}
      - object_on_table
      - object_upright
