"""frida_bt as ROS 2 servers: ``frida-bt serve sim`` and ``frida-bt serve manipulation``.

* :mod:`.sim_node` serves the simulated FRIDA behind FRIDA's own lower-level
  endpoints (motion, gripper, perception, grasps, heatmap, scene), with
  ``/clock`` on sim time and the frida_bt extensions (oracle, reset);
  :mod:`.simloop` owns the physics thread and states the stepping rule,
  :mod:`.servant` what each request does in frida_bt values.
* :mod:`.manipulation` is a drop-in for FRIDA's manipulation_core:
  ManipulationAction and GoToHand running frida_bt's trees; :mod:`.tasks` maps
  goals to tree runs.

Nothing here is imported by ``import frida_bt``; rclpy loads only when a server starts.
"""
