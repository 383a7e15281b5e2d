"""The checks layer: what a trajectory shows. Errors over time, V(t) and settling
(:mod:`.metrics`), the paper's claims with their verdicts (:mod:`.claims`), and
closed-form checks of MuJoCo's contact model (:mod:`.contact`). Checks read
trajectories; they never simulate the closed loop."""
