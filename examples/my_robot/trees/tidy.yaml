tree: tidy
description: >
  Tidy one object: pick it with frida's packaged pick (top-down first, staying
  at the lift pose so a held can does not pivot), then place it with frida's
  place near another object.  When either fails, the whole pick-and-place is
  tried once more: a place that let go of the object leaves it on the table,
  where the second pick finds it again.
params:
  object: {type: str, required: true, doc: label of the object to tidy}
  close_to: {type: str, default: "", doc: "label of an object to put it beside ('' = anywhere)"}
  attempts: {type: int, default: 2, min: 1, max: 5, doc: tries of the whole pick-and-place}
outputs: [picked]
root:
  retry:
    name: tidy
    attempts: $attempts
    child:
      sequence:
        name: pick_and_place
        children:
          - include:
              name: pick
              tree: frida:pick.yaml
              params: {object: $object, stay_lifted: true, first_config: top}
              remap: {pick_result: picked}
          - include:
              name: place
              tree: frida:place.yaml
              params: {close_to: $close_to, look_here: true}
              remap: {pick_result: picked}
