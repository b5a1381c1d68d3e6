# Top-down grasps of low bodies (a few centimetres high: slabs, stepped blocks), the fallback
# after the top config (look_and_grasp.yaml, for clusters at most 4 cm high).  A slab wider than
# the opening is taken by a part of it that fits: a raised step, a ridge or a lobe, the pads
# reaching down its side walls.  Those walls are short: a 30 mm body's walls end where the
# tips must stop above the table or on the step below, and a single view sees a few points
# of them, so a patch reaches 6-15 mm down the pads, which the top config's min_patch (15 mm:
# a mug's rim is a pivot) refuses.  A low body held by such a patch does not pivot out of the
# pads as a rim at the top of a tall one does (docs/grasping.md gives the measured share; 6 mm
# picked more of those slabs than 8 mm or 5 mm).  The tips may come
# 2 mm (not 4) from the table: a 30 mm body's pads end low.  Everything else is the top
# config's.  Units: metres.
extends: top
filters:
  min_patch: 0.006
  table_clearance: 0.002
