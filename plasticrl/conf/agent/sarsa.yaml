# SARSA(lambda) with hashed tile coding (Section 3.2, Appendix A); settings per task in conf/sarsa/<task>.yaml.
name: sarsa
memory: 1000000              # hashed feature table size (Section 3.5: 10^6)
settings: ${sarsa.${observability}}
