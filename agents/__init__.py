"""mobman's distributed system: bus, messages, agents, virtual robot and the ``mobman`` CLI."""
