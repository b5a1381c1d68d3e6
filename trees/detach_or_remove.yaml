tree: detach_or_remove
description: >
  Take the object out of the hand in the planning scene once the gripper has
  let it go: detach it, or, when the detach fails, remove it from the scene,
  so that nothing stays attached to a hand that holds nothing (planning would
  carry it).  After a flat (cutlery) pick, which attached nothing, the detach
  fails and the removal finds nothing to remove.
root:
  selector:
    name: detach_or_remove
    children:
      - detach_object
      - remove_object
