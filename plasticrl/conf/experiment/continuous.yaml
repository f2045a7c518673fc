# @package _global_
# Continuous control at this machine's budget (issue 35; docs/continuous.md): a plastic [obs, 128, 64, act] policy from
# random starting weights on HalfCheetah-v5 (pip install 'plasticrl[mujoco]'), evolved with OpenAI-ES. The rule is the
# paper's shared Eq. 3 by default; rule=abcd_synapse (per-synapse ABCD) and rule=static (no plasticity) are the other
# cells. A lifetime is 3 episodes of 200 steps; the fitness scores the last one (learning within the lifetime counts).
#   plasticrl +experiment=continuous rule=abcd_synapse seed=1
#   plasticrl +experiment=continuous agent=rule agent.weights=<run>/rule_final.json task.variant={actuator_gear: {bfoot: 0.0}}
defaults:
  - override /task: gym
  - override /optimizer: openai_es
  - _self_
task:
  id: HalfCheetah-v5
  max_steps: 200
  clip: 10.0                 # velocities have no bounds: each component passed as it is, clipped to +-10
  fitness: {trials: 1, episodes: 3, last: 1, mode: sampled}
policy:
  hidden: [128, 64]
  init: normal               # N(0, 0.1^2), drawn from each trial's own stream
  init_scale: 0.1
optimizer:
  population: 32
evolution:
  trials: 1
  generations: 30
evaluation:
  trials: 10
  episodes: 3
  last: 1
