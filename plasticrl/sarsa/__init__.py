"""SARSA(lambda) with hashed tile coding (Section 3.2, Appendix A) and Table 1's target performance.

* :mod:`.tiles`     — Sutton's hashed tile coding as numba kernels;
* :mod:`.agent`     — SARSA(lambda) kernels and :func:`run_sarsa`;
* :mod:`.table1`    — :func:`table1`, the exact-optimum search and the SARSA sweep;
* :mod:`.reference` — plain-Python versions for tests and the benchmark; :mod:`.bench` — measurements.

(``table1`` here is the function; the module is ``plasticrl.sarsa.table1`` in ``sys.modules``.)
"""

from plasticrl.sarsa.agent import SarsaSettings, run_sarsa
from plasticrl.sarsa.table1 import table1

__all__ = ["SarsaSettings", "run_sarsa", "table1"]
