"""What a person reads: the paper's figures, the claims, the feasible region, Rerun recordings."""
