# Any gymnasium environment with a Box observation and Discrete or Box actions (docs/gym.md, docs/continuous.md, docs/semantics.md):
#   plasticrl task=gym task.id=CartPole-v1 task.observe=[0,2]
#   plasticrl task=gym task.id=plasticrl/MountainCar-v0 +task.kwargs.observability=partial   (= task=mountain_car)
name: ${.id}               # the task's name in the tables and the run directory
family: gym
id: null                   # the gymnasium id (required)
kwargs: {}                 # passed to gymnasium.make: +task.kwargs.<key>=<value>
observe: null              # observed components of the Box, e.g. [0, 2]; null: all of them
scale: bounds              # bounds: each component with finite Box bounds mapped onto [-1, 1], the others as they are; none: all as they are
max_steps: null            # the step cap of an episode (passed as max_episode_steps); null: the env's own time limit
learn_on_truncation: true  # the rule learns from a truncated episode's last transition too (as from a terminal one; the fused loop's step cap)
clip: null                 # each observed component, after scaling, clipped to [-clip, clip] (null: none); Box bounds that are infinite pass as they are
variant: null              # a changed MuJoCo body: {body_mass: {torso: 2.0}, actuator_gear: {bthigh: 0.0}} (plasticrl/gym/variant.py)
reward_scale: 1.0          # the rule sees the env's reward / reward_scale (returns sum the raw rewards)
max_return: null           # the best possible return, if known: evolution.target's default (CartPole-v1: 500)
fitness: {trials: 1, episodes: 10, last: 3, mode: sampled}   # Section 3.5's stationary-task fitness
