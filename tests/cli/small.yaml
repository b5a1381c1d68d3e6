tree: small
description: a guard over a slow move, then a detection retried twice
params:
  object: {type: str, default: bottle, doc: label to find}
root:
  sequence:
    name: small
    children:
      - guard:
          name: watched
          when: {is_one_of: {name: is_bottle, value: $object, options: [bottle, cup]}}
          child: {move_joints: {name: to_stare, pose: table_stare}}
      - retry:
          name: find
          attempts: 2
          child:
            detect: {label: $object}
