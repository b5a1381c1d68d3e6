tree: grasp_config
description: >
  The ranked grasps of one approach config: generate up to max_grasps
  candidates for the object's cluster, then try them best first
  (grasp_attempt.yaml), at most max_grasps of them within grasp_budget sim
  seconds.  Frontal grasps are tried only on an object at least 6 cm tall
  (FRIDA skips them below).  look_and_grasp.yaml includes it once per config
  it tries.
params:
  config: {type: str, required: true, choices: [frontal, top, low], doc: approach config of the candidates}
  max_grasps: {type: int, default: 5, min: 1, max: 20, doc: grasp candidates tried}
  grasp_budget: {type: float, default: 120.0, min: 1.0, doc: sim seconds for the candidates}
inputs: [cluster, target]
root:
  sequence:
    name: grasp_config
    children:
      - selector:
          name: suits_the_object
          children:
            - is_one_of: {name: not_frontal, value: $config, options: [top, low]}
            - is_tall: {min_height: 0.06}
      - generate_grasps: {config: $config, max_candidates: $max_grasps}
      - try_each:
          name: grasps
          candidates: grasps
          item: grasp
          max: $max_grasps
          budget: $grasp_budget
          child:
            include: {tree: grasp_attempt.yaml}
