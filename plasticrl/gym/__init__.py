"""Our tasks as gymnasium environments (envs), any gymnasium environment as a task (task), and PlasticAgent, an
evolved rule in one's own loop (agent)."""
