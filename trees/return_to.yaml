tree: return_to
description: >
  Return the arm to a named pose (nav_pose after a pick, table_stare after a
  place or a pour), trying the joint move again up to attempts times.
params:
  pose: {type: str, required: true, choices: [nav_pose, table_stare], doc: the named pose to return to}
  attempts: {type: int, default: 5, min: 1, max: 10, doc: tries of the joint move}
root:
  retry:
    name: return
    attempts: $attempts
    child:
      move_joints: {name: to_pose, pose: $pose, velocity: 0.5}
