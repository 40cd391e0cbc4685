"""Limits of campaign files (a light module: the CLI reads it to build its options)."""

MAX_RUNS = 100_000  # a campaign expanding to more runs is refused unless the limit is raised (--max-runs)
