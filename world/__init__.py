"""The simulated home: a MuJoCo Kinova Gen3 Lite at a table with household objects.

Nothing here knows about language or the agent. Only the sim robot node (`world.node`),
the `pga sim …` commands and the benchmarks import this package.
"""
