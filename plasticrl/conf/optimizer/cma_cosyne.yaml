# CMA-CoSyNe (Section 3.3): CoSyNe whose every evaluation is cma_iterations iterations of (1+1)-CMA-ES.
# Keys and defaults (Section 3.5's pole-balancing values) in plasticrl.optim.settings.CMACoSyNeSettings.
defaults:
  - cma_cosyne_schema
  - _self_
name: cma_cosyne
