tree: back_off
description: >
  Let go after a failed grasp attempt: open the gripper, and detach the object
  when the planning scene has it attached (is_attached: an attempt that failed
  before its attach, or a flat grasp, attached nothing), so that the next
  candidate starts with an open, empty hand.  grasp_attempt.yaml and
  flat_attempt.yaml include it before they retreat.
root:
  sequence:
    name: let_go
    children:
      - open_gripper
      - selector:
          name: detach_if_attached
          children:
            - invert: {name: not_attached, child: is_attached}
            - detach_object
