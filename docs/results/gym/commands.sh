#!/usr/bin/env bash
# Issue 23, item 4: a rule evolved and tested on gymnasium's own environments (task=gym), at a small stated budget:
# 1 evolutionary trial x 10 generations of CoSyNe with population 30 (fitness: 1 RL trial x 10 episodes, last 3),
# then the best rules of generation 0 and of the run tested for 10 trials x 30 episodes (last 10). Seed 0.
# LunarLander-v3 needs the box2d extra (pip install 'plasticrl[box2d]'). Resumable: a finished run is skipped.
# Summaries: python docs/results/gym/summarise.py -> docs/results/gym/summary.csv
set -u
cd "$(dirname "$0")/../../.."
PL=${PL:-.venv/bin/plasticrl}
B="evolution.trials=1 evolution.generations=10 optimizer.population=30 evaluation.trials=10 evaluation.episodes=30 evaluation.last=10 evaluation.progress=false seed=0"
mkdir -p outputs/gym
for spec in "cartpole|task.id=CartPole-v1 task.observe=[0,2] task.max_return=500" "acrobot|task.id=Acrobot-v1" \
            "mountaincar|task.id=MountainCar-v0" "lunarlander|task.id=LunarLander-v3 task.reward_scale=100"; do
  name=${spec%%|*}; ov=${spec#*|}
  out=outputs/gym/$name
  [ -f "$out/online.parquet" ] && continue
  /usr/bin/time -f "%e" -o "$out.time" $PL task=gym $ov $B hydra.run.dir=$out > "$out.log" 2>&1 || echo "failed: $out"
done
# cart pole once more at a larger budget: 30 generations of population 50, fitness over 3 RL trials
out=outputs/gym/cartpole_p50g30
[ -f "$out/online.parquet" ] || /usr/bin/time -f "%e" -o "$out.time" $PL task=gym task.id=CartPole-v1 task.observe=[0,2] \
  task.max_return=500 evolution.trials=1 evolution.generations=30 optimizer.population=50 task.fitness.trials=3 evaluation.trials=10 \
  evaluation.episodes=30 evaluation.last=10 evaluation.progress=false seed=0 hydra.run.dir=$out > "$out.log" 2>&1 \
  || echo "failed: $out"
