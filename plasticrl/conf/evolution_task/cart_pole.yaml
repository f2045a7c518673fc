# Cart pole's validation horizon (evolution.select=validated): the test's 1000 episodes at the 100,000-step cap
# would cost far more than training, so candidates are re-run for 20 episodes, scored on the last 10, over the
# fitness's 5 trials (its tie-break branches matter here; docs/semantics.md, "The final rule's selection").
validation:
  trials: 5
  episodes: 20
  last: 10
