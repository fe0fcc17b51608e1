# Behaviour cloning at data scale, sized for 2 CPU cores in about an hour: LEAP tabletop
# episodes on the procedural set and the 50 household objects (74; 80 % of them to train
# on, 20 % held out), grasps synthesised for the object's most probable rest pose on the
# table (16 per object), four episodes per validated grasp (`episodes_per_grasp`), each
# from its own start over the object reaching for the grasp turned least from the hand
# (`grasp_choice: nearest`), DexScrew's BC in the object's table frame with its
# ablation variants (tactile on/off x history K = 5 / 1), closed-loop evaluation on the
# held-out objects beside the expert-replay baseline, and the report.
#   factory run pipelines/bc_leap.yaml --jobs 2          (2 CPU cores, about 40 min)
#   factory run pipelines/bc_leap.yaml --device cuda     (NVIDIA H100 / H200)
# The BC reads no camera, so episodes record none (set trajectories.cameras for policies
# that do).
name: bc_leap
seed: 0
outputs: outputs/bc_leap
stages:
  - id: objects
    uses: objects
    with:
      sources: ["procedural", "household:all"]
      scales: [0.08]
      coacd_max_convex_hull: 16
      coacd_mcts_iterations: 30
      coacd_resolution: 1000
  - id: grasps
    uses: grasps
    needs: [objects]
    with: {hand: leap, n_seeds: 16, screen: 4, oversample: 4, mu: 0.3, dist_grasp: 0.0005, table: {}}
    resources: {gpus: 1}
  - id: validate
    uses: validate
    needs: [grasps, objects]
    with: {protocol: factory}
    resources: {gpus: 1}
  - id: trajectories
    uses: trajectories
    needs: [objects, grasps, validate]
    with: {cameras: [], episodes_per_grasp: 4, grasp_choice: nearest, start: above, cone_deg: 45.0}
  - id: export
    uses: export
    needs: [trajectories, objects, grasps, validate]
    with: {splits: [0.8, 0.0, 0.2]}
  - id: train
    uses: train
    needs: [export]
    with:
      policy: {type: bc}
      variants:
        tactile_k5: {}
        tactile_k1: {history: 1}
        notactile_k5: {use_tactile: false}
        notactile_k1: {use_tactile: false, history: 1}
      steps: 3000
      batch_size: 256
      checkpoint_every: 1000
      threads: 1
    resources: {gpus: 1}
  - id: eval
    uses: eval
    needs: [train, export, objects, trajectories]
    with: {episodes_per_object: 5, max_s: 10.0}
  - id: stats
    uses: stats
    needs: [objects, grasps, validate, trajectories, export, train, eval]
