# CoSyNe (Gomez, Schmidhuber & Miikkulainen 2008, Algorithm 2). Fitness is maximised.
name: cosyne
population: ${task.evolution.population}
mutation_prob: ${task.evolution.mutation_prob}
mutation_scale: ${task.evolution.mutation_scale}   # Cauchy noise scale
permutation_prob: 1.0        # Section 3.5
permute_offspring: true      # JMLR p. 956 "permuted all members"
elitism: true                # best row kept out of the permutation (docs/semantics.md)
n_offspring: null            # null: population // 4
init_range: [-1.0, 1.0]
cma_iterations: 20           # used by cma_cosyne only
cma_sigma: 1.0
cma_variant: "2009"
lamarckian: true
