"""The pybullet simulation of FRIDA's arm: world, arm, gripper, camera, detector, scenes, oracles.

Start at :mod:`.world` (``SimWorld``, ``SimConfig``); ``docs/sim.md`` describes
the frames, the camera mount, the object library, the scene format and the
oracles.  Nothing here is imported by ``import frida_bt``.
"""
