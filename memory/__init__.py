"""The personal memory graph: SQLite (stdlib) plus image and embedding files beside it."""
