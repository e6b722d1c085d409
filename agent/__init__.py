"""The dialogue agent: intents, dialogue manager, voice, remote API and the `pga` command.

Importing `agent` loads no torch, mujoco or textual (tests/test_import_hygiene.py).
"""
