"""Perception on numpy/open3d clouds: pick and place clouds, heatmap placing, flat and rim grasps.

``camera_perception.CameraPerception`` implements ``backends.base.Perception``
over any ``FrameSource`` + ``Detector``; ``heatmap.HeatmapPlacing`` implements
``backends.base.Placing``.  The algorithms are plain functions in ``pick``,
``place``, ``heatmap``, ``snap`` and ``flat_grasp`` over link_base clouds;
``synthetic`` and ``synthetic_camera`` ray-cast labelled test scenes.  See
docs/perception.md.
"""
