# CoSyNe (Gomez, Schmidhuber & Miikkulainen 2008, Algorithm 2). Fitness is maximised.
# Every key and its default is defined once, in plasticrl.optim.settings.CoSyNeSettings (the schema below);
# Section 3.5's per-task values are in conf/optimizer_task/cosyne_<task>.yaml.
defaults:
  - cosyne_schema
  - _self_
name: cosyne
