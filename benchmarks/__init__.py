"""`pga bench …`: benchmark harnesses. They may read simulation truth, for scoring only."""
