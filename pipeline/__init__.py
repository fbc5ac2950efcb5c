"""Stage entry points and the code that runs simulations, sweeps, energetics, figures and recordings."""
