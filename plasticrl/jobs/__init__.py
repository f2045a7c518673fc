"""The agents: one module each, each exposing ``prepare(cfg, task) -> Job``.

* :mod:`.rule`      -- test given rule weights (Table 4's, or a saved rule file);
* :mod:`.evolve`    -- the paper's protocol: evolve rules (Sections 3.3-3.5), then test the best;
* :mod:`.sarsa`     -- the SARSA(lambda) baseline's testing phase;
* :mod:`.reproduce` -- one task's share of the paper's tables and figures, part by part.

Below them, :mod:`.common` holds what they share (the job and its result, the testing phase, the
summary line). Above them only :mod:`plasticrl.jobs.experiment` (validation and the registry) and the API.
"""
