#!/usr/bin/env bash
# Issue 35's grid (docs/continuous.md): each cell evolves a rule (or a static network) with OpenAI-ES at the budget of
# conf/experiment/continuous.yaml, tests it on the training body (the evolve run's test phase) and on a changed one
# (agent=rule with task.variant, or Pendulum's gravity), every test from random starting weights. Resumable: a finished
# run is skipped. Then: python -m plasticrl.report continuous outputs/continuous --out docs/results/continuous
set -u
PL="python -m plasticrl.cli"
OUT=${OUT:-outputs/continuous}
cell() {  # env rule seed [tag overrides]: a tagged cell adds its overrides (another optimiser, another selection)
  local env=$1 rule=$2 seed=$3 tag=${4:-} more=${5:-} extra ood
  if [ "$env" = HalfCheetah-v5 ]; then
    extra=""; ood="task.variant={actuator_gear:{bfoot:0.0}}"
  else
    extra="task.id=$env policy.hidden=[32]"; ood="+task.kwargs.g=12.0"
  fi
  local dir=$OUT/$env/$rule/s$seed
  if [ -n "$tag" ]; then extra="$extra $more"; dir=$OUT/$env/$rule.$tag/s$seed; fi
  mkdir -p $(dirname $dir)
  [ -f $dir/online.parquet ] || $PL +experiment=continuous $extra rule=$rule seed=$seed threads=1 evaluation.progress=false \
      hydra.run.dir=$dir > $dir.log 2>&1
  [ -f $dir/ood/online.parquet ] || $PL +experiment=continuous $extra rule=$rule seed=$seed threads=1 evaluation.progress=false \
      agent=rule agent.weights=$dir/rule_final.json agent.label=rule_final "$ood" hydra.run.dir=$dir/ood > $dir.ood.log 2>&1
  echo "$(date +%T) $env $rule $tag s$seed"
}
for env in Pendulum-v1 HalfCheetah-v5; do
  for seed in 0 1 2; do
    for rule in eq3 abcd_synapse static; do
      cell $env $rule $seed
    done
  done
done
# A second optimiser where the budget allows: the paper's shared rule under the paper's CoSyNe (6 weights), the same
# 960 evaluations (population 32 x 30 generations).
for seed in 0 1 2; do
  cell HalfCheetah-v5 eq3 $seed cosyne optimizer=cosyne
done
# The final rule chosen on fresh lifetimes (issue 34's lever): each run's 10 best distinct candidates re-run on 3
# fresh lifetimes, the best mean kept (30 lifetimes a run, 3% of its training's).
for seed in 0 1 2; do
  for rule in eq3 abcd_synapse static; do
    cell HalfCheetah-v5 $rule $seed validated evolution.select=validated
  done
done
