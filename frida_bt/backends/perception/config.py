"""Tuning of the open3d perception backend, starting from FRIDA's real numbers.

Each dataclass groups one pipeline's knobs; the defaults cite FRIDA's value
(reference notes §3) where ours differ and say why.  Distances are metres,
angles radians.  Nothing here imports numpy or open3d.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class PickConfig:
    """Pick perception: crop, voxel, horizontal plane, clusters, primitives."""

    crop_xy: float = 0.5
    """Half-size of the crop box around the detected point in x and y (FRIDA ±0.5 m)."""
    crop_z: float = 0.3
    """Half-size of the crop box in z (FRIDA ±0.3 m)."""
    max_points: int = 60_000
    """The plane is fitted on about this many cropped points, taken by a fixed stride.

    A 720p ZED cloud at 0.6 m has ~1 mm point spacing, far finer than the 2 cm plane voxel,
    so the stride loses nothing the voxel keeps; all cropped points are still classified."""
    voxel: float = 0.006
    """Voxel size for clustering.  FRIDA downsamples at 0.01 m; 6 mm keeps a 2 cm gap
    between neighbouring objects at least three voxels wide."""
    plane_voxel: float = 0.02
    """Coarser voxel on which RANSAC runs: the plane needs few points, and fewer is faster."""
    plane_distance: float = 0.008
    """RANSAC inlier distance.  FRIDA uses 0.03 m, which also eats the bottom 3 cm of every
    object; the final table band is ``table_band`` from the refined plane."""
    table_band: float = 0.007
    """Points closer than this to the refined plane are table, the rest stand on it."""
    max_tilt: float = math.radians(5.0)
    """Largest angle between the plane normal and +z (FRIDA: 5 deg)."""
    ransac_iterations: int = 300
    """RANSAC trials per attempt.  FRIDA: 1000 on the full cloud; ours runs on a crop
    that is mostly table, where 300 trials find the plane with near certainty."""
    plane_attempts: int = 3
    """Planes tried (removing each rejected one) before failing with NO_PLANE."""
    cluster_eps: float = 0.013
    """DBSCAN radius: a bit over two voxels, under the 2 cm gap we must keep open."""
    cluster_min_points: int = 4
    """DBSCAN core-point neighbour count (voxel centres)."""
    min_cluster_voxels: int = 8
    """Clusters with fewer voxels are noise, not objects."""
    fragment_gap: float = 0.025
    """A cluster that does not stand on the table, reaches no higher than the object and
    comes this close to it is a part of it the view split off (a mug's handle seen
    without its arms, measured in 26 of 100 mug scenes); 0 keeps every split."""
    fragment_min_height: float = 0.02
    """Lowest point above the plane, metres, from which a cluster counts as not standing
    (the visible foot of a standing object is within the 7 mm table band)."""
    max_point_distance: float = 0.05
    """The chosen cluster must come this close to the requested point, else NO_CLUSTER."""
    table_thickness: float = 0.025
    """Thickness of the table collision box below the plane (FRIDA: 0.025 m)."""
    primitive: str = "auto"
    """Object and others as 'auto' (a cylinder when the outline is round, else a box),
    'box' (fitted, yaw-oriented), 'cylinder', or 'spheres' (FRIDA's voxel spheres)."""
    sphere_voxel: float = 0.03
    """FRIDA's object sphere grid (0.03 m, radius 0.015); used when primitive == 'spheres'."""
    primitive_padding: float = 0.005
    """Padding added on every side of fitted boxes and cylinders."""


@dataclass(frozen=True)
class PlaceConfig:
    """Place perception: the support plane at a given height."""

    min_height: float = -0.4
    """Height window in link_base when the request gives none.  FRIDA's 0.1–1.5 m is in
    base_link (floor level); link_base sits ~0.52 m higher, at about table height, and
    the floor (~-0.6 m) must stay out of the window."""
    max_height: float = 1.0
    max_range: float = 1.5
    """Points farther than this from the arm base in xy are ignored (FRIDA: 5 m)."""
    voxel: float = 0.01
    plane_distance: float = 0.008
    max_tilt: float = math.radians(5.0)
    ransac_iterations: int = 300
    plane_attempts: int = 3
    obstacle_band: float = 0.008
    """Points this far above the plane or more, over the surface, are obstacles."""
    obstacle_max_height: float = 0.4
    """Points higher above the plane than this are not obstacles on it (a shelf above)."""


@dataclass(frozen=True)
class HeatmapConfig:
    """FRIDA's heatmap place (heatmapPlace_Server.py), vectorised, with its defects fixed."""

    grid: float = 0.015
    """Cell size (FRIDA 15 mm)."""
    heat_length: float = 0.30
    """Span of the heat kernel over the surface (FRIDA: 21 cells, sigma 10 cells)."""
    cool_length: float = 0.15
    """Span of the cool kernel over empty cells (FRIDA: 11 cells, sigma 5 cells)."""
    cool_multiplier: float = 10.0
    max_distance: float = 0.8
    """Cells farther than this from the arm base in xy are ignored (PLACE_MAX_DISTANCE)."""
    min_distance: float = 0.30
    """Cells nearer than this to the arm base are ignored: holding an object there folds the
    arm onto itself and the base (the sim's IK finds no collision-free pose at 0.21 m)."""
    falloff: float = 0.30
    """close_point and close_by: weight falls to zero this far from the reference, metres."""
    side_cone: float = math.radians(45.0)
    """A close_by side request accepts cells within this angle of the named direction."""
    forward_yaw: float = -math.pi / 2
    """Heading of the robot's forward (+x of base_link, REP-103) in the cloud's frame.

    The sim's link_base has the table along -y (joint1 = -90 deg faces forward), so
    forward is yaw -90 deg; a cloud already in base_link would use 0."""
    base_xy: tuple[float, float] = (0.0, 0.0)
    """Where the robot stands in the cloud's frame, for prefer_closest and max_distance."""
    min_separation: float = 0.06
    """Ranked candidates are at least this far apart, so try-each gets real alternatives."""
    fill_holes: int = 1
    """Cells of morphological closing on the surface mask: fills dropout pinholes."""
    hand_margin: float = 0.015
    """Free gap kept between the placing hand (PlaceRequest.hand) and any obstacle as tall as
    its lowest point, metres: the object lands up to ~1 cm from its place point."""


@dataclass(frozen=True)
class FlatConfig:
    """Flat-object (cutlery) and rim (bowl) grasp estimation from the detection box."""

    roi_margin: int = 6
    """Least pixels added around the detection box (a quarter of the box's size if more)."""
    max_depth: float = 3.0
    """Depth beyond this is invalid (also drops the far-plane pixels of a sim render)."""
    plane_distance: float = 0.004
    min_height: float = 0.0015
    """Object points stand at least this high above the table (FRIDA: 1 mm nearer in depth)."""
    max_height: float = 0.05
    """... and at most this high (FRIDA: 50 mm)."""
    blob_eps: float = 0.012
    """Clustering radius for the largest blob of object points: bridges the occlusion shadow
    a thick spoon bowl casts on its handle when seen end-on (measured up to ~1 cm)."""
    min_points: int = 30
    min_elongation: float = 2.0
    """Ratio of the principal standard deviations below which NOT_ELONGATED (FRIDA: 2.0)."""
    handle_shift: float = 0.60
    """Grasp shift from the centre toward the handle end, as a fraction of the 90th-percentile
    half-length (FRIDA: 0.60)."""
    grasp_height: float = 0.003
    """Grasp frame height above the table (FRIDA: +0.003 m)."""
    max_attempts_factor: int = 3
    """A flat estimate captures up to this many frames per sample wanted (misses are skipped)."""
    rim_band: float = 0.03
    """Rim: the top ring is within this of the 90th-percentile height (FRIDA: 0.03)."""
    rim_nearest_fraction: float = 0.05
    """Rim: the grasp point is the median of this fraction of ring points nearest the robot."""
    base_xy: tuple[float, float] = (0.0, 0.0)


@dataclass(frozen=True)
class PerceptionConfig:
    """Everything the perception backend needs, plus the explicit thread count."""

    pick: PickConfig = field(default_factory=PickConfig)
    place: PlaceConfig = field(default_factory=PlaceConfig)
    heatmap: HeatmapConfig = field(default_factory=HeatmapConfig)
    flat: FlatConfig = field(default_factory=FlatConfig)
    threads: int = 2
    """open3d worker threads, set explicitly (the default follows the machine)."""
