"""Analysis of runs: gait metrics, the SMER link, walking, the comparison with the paper."""
