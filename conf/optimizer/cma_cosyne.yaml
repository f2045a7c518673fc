# CMA-CoSyNe (Section 3.3): CoSyNe whose every evaluation is 20 iterations of (1+1)-CMA-ES.
defaults: [cosyne]
name: cma_cosyne
