tree: release
description: Let the person take the object - open the gripper, then drop it from the planning scene.
root:
  sequence:
    name: release
    children:
      - open_gripper
      - detach_object
