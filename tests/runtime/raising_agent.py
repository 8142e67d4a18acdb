"""An agent kind of a user's own that fails in its setup (tests of a death at start-up)."""

from agents.runtime import Agent


class SetupFails(Agent):
    """Raises in :meth:`on_setup`, as a user's kind with a bad setting would."""

    kind = "setup_fails"

    def on_setup(self) -> None:
        """Refuse to start."""
        raise RuntimeError("no gripper on /dev/ttyUSB0")
