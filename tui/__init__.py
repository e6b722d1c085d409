"""The terminal chat UI (textual): a view of the agent's event stream."""
