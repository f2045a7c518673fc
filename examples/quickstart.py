"""plasticrl from Python in a few seconds: evolve a rule, test it, test Table 4's rule, and drive a
gymnasium environment with your own agent.

    python examples/quickstart.py
"""

import numpy as np

import plasticrl

# 1. The paper's protocol at a tiny budget: 1 evolutionary trial of 3 generations (population 20),
#    then the best rules of generation 0 and of the run, tested for 3 trials x 30 episodes.
run = plasticrl.evolve("mountain_car", trials=1, generations=3, optimizer__population=20,
                       evaluation__trials=3, evaluation__episodes=30, evaluation__last=10, progress=False)
print(run.evolution[["generation", "best", "mean", "best_ever"]].to_string(index=False))
print("rule_final weights (pre, post, theta, r, bias, out):", np.round(run.rules["rule_final"], 3))

# 2. Test any rule: a weight vector, "paper" (Table 4) or a saved rule file; the online table back.
df = plasticrl.test_rule("paper", "acrobot", trials=2, episodes=20, progress=False)
print("Table 4's acrobot rule, mean return of the last 10 episodes:", df[df.episode >= 10]["return"].mean())

# 3. The tasks as gymnasium environments (pip install 'plasticrl[gym]'): a random agent on the NS task.
try:
    import gymnasium
except ImportError:
    print("gymnasium not installed: skipping the environment example")
else:
    env = gymnasium.make("plasticrl/NSMountainCar-v0", observability="partial")
    obs, info = env.reset(options={"episode": 150})  # the schedule's 'hard' block (p = 1)
    rng = np.random.default_rng(0)
    total, done = 0.0, False
    while not done:
        obs, r, terminated, truncated, info = env.step(int(rng.integers(3)))
        total += r
        done = terminated or truncated
    print(f"random agent on NS mountain car at p = {info['level']}: return {total:.0f}")
