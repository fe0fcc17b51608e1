# The smallest real run of every stage, for the end-to-end test (tests/test_smoke.py):
# one procedural box, eight LEAP seeds, validation, one episode (kept even if it fails),
# export and report.
name: smoke
seed: 0
outputs: outputs/smoke
stages:
  - id: objects
    uses: objects
    with:
      sources: ["procedural:1"]
      scales: [0.08]
      coacd_mcts_iterations: 10
      coacd_resolution: 300
  - id: grasps
    uses: grasps
    needs: [objects]
    with: {hand: leap, n_seeds: 8}
  - id: validate
    uses: validate
    needs: [grasps, objects]
  - id: trajectories
    uses: trajectories
    needs: [objects, grasps, validate]
    with: {max_episodes: 1, keep_failed: true, image_size: [32, 32]}
  - id: export
    uses: export
    needs: [trajectories, objects, grasps, validate]
  - id: stats
    uses: stats
    needs: [objects, grasps, validate, trajectories, export]
