"""Many runs: the configuration schema, run folders, sweeps and their aggregated tables."""
