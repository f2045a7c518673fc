# OpenAI-ES (Salimans et al. 2017) with Najarro & Risi's (2020) HebbianMetaLearning settings; fitness maximised.
# Keys and defaults in plasticrl.optim.settings.OpenAIESSettings (sources in docs/semantics.md). HebbianMetaLearning's
# exact update: optimizer.update=sgd optimizer.learning_rate=0.2 optimizer.learning_rate_decay=0.995
defaults:
  - openai_es_schema
  - _self_
name: openai_es
