tree: low_grasps
description: >
  The low config's ranked grasps (grasp_config.yaml with config low), for an
  object at most 4 cm high: top-down grasps of a step, ridge or lobe of a slab
  wider than the opening, whose short walls the top config refuses.
  look_and_grasp.yaml tries it after the top config; it gets max_grasps and
  grasp_budget by inherit.
params:
  max_grasps: {type: int, default: 5, min: 1, max: 20, doc: grasp candidates tried}
  grasp_budget: {type: float, default: 120.0, min: 1.0, doc: sim seconds for the candidates}
inputs: [cluster, target]
root:
  sequence:
    name: low_grasps
    children:
      - is_low: {max_height: 0.04}
      - include: {name: low_top_grasps, tree: grasp_config.yaml, params: {config: low}, inherit: true}
