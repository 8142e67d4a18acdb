"""Who may send which content kind to whom: each agent kind's grants, resolved for a swarm.

The router binds a sender to its credential (:mod:`agents.runtime.security`); this module
says what that sender may *ask*. An agent kind lists, beside its handlers, who may send each
content kind it handles (:attr:`Agent.accepts <agents.runtime.agent.Agent.accepts>`)::

    class LMRA(Agent):
        accepts = {MoveTo: ("hmra", OPERATORS), ProtectiveStop: ("sa", OPERATORS)}

A sender is named by an agent *kind* (every agent of that kind in the swarm), a tool's
identity (``launcher``, ``repl``, ``view``), or a group: :data:`AGENTS` (every agent of the
swarm) or :data:`OPERATORS` (the tools a person drives: ``repl``, ``view``, and ``launcher``,
which holds every credential of its swarm: to refuse it would guard nothing). Nothing is
granted by default: a handler registered for a kind its agent grants no one is an error at
setup, so a new message kind or agent kind cannot be served without its row.

Resolved against a swarm's roster (agent name → kind), the grants make a table
(:class:`PermissionTable`): the receiver refuses a request outside it (``failure``, error
``not_permitted``, counted, never acted on), and the router lets an identity put only on the
inboxes of the agents it may address and of those that may address it (their replies).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from .security import TOOLS, Role

AGENTS = "@agents"  # every agent of the swarm
OPERATORS = "@operators"  # the tools a person drives: the REPL, the view, the launcher
OPERATOR_ROLES = (Role.OPERATOR, Role.LAUNCHER)  # the launcher holds every credential anyway
Senders = tuple[str, ...]  # agent kinds, tool identities, groups


@dataclass(frozen=True)
class Grant:
    """One row of a swarm's table: ``senders`` (identities) may send ``content`` to ``receiver``."""

    receiver: str
    content: str
    senders: tuple[str, ...]


class Permissions:
    """What one agent accepts, and from whom: its kind's grants, resolved against its swarm.

    Args:
        grants: content kind → who may send it (agent kinds, tool identities, groups).
        roster: the swarm's agents, name → kind; None (an agent built by hand, as in unit
            tests) takes a sender's name for its kind.
    """

    def __init__(self, grants: Mapping[str, Senders], roster: Mapping[str, str] | None = None):
        """Keep the grants; answers are cached per (sender, content kind)."""
        self.grants = dict(grants)
        self.roster = None if roster is None else dict(roster)
        self._answers: dict[tuple[str, str], bool] = {}

    def within(self, roster: Mapping[str, str]) -> Permissions:
        """The same grants, resolved against ``roster`` (name → kind)."""
        return Permissions(self.grants, roster)

    def permits(self, sender: str, content: str) -> bool:
        """Whether identity ``sender`` may send a ``content`` (its kind name) here."""
        answer = self._answers.get((sender, content))
        if answer is None:
            who = self.grants.get(content, ())
            answer = self._answers[sender, content] = any(self._is(sender, w) for w in who)
        return answer

    def _is(self, sender: str, who: str) -> bool:
        """Whether ``sender`` is one of ``who`` (a kind, an identity, a group)."""
        role = TOOLS.get(sender)
        if role is Role.OBSERVER:  # a recorder or a replay asks nothing, whatever a row says
            return False
        if role is not None:  # a tool: by its identity, or as an operator
            return who == sender or (who == OPERATORS and role in OPERATOR_ROLES)
        kind = sender if self.roster is None else self.roster.get(sender)
        if kind is None:  # nobody of this swarm
            return False
        return who == AGENTS or who == kind


@dataclass(frozen=True)
class PermissionTable:
    """A swarm's grants resolved to identities: one :class:`Grant` per (receiver, content)."""

    rows: tuple[Grant, ...]

    @classmethod
    def of(
        cls, grants: Mapping[str, Mapping[str, Senders]], roster: Mapping[str, str]
    ) -> PermissionTable:
        """A swarm's table: ``grants`` {agent name: its kind's grants}, ``roster`` name → kind."""
        identities = sorted(set(roster) | {n for n, r in TOOLS.items() if r is not Role.OBSERVER})
        rows = []
        for receiver in sorted(grants):
            permissions = Permissions(grants[receiver], roster)
            for content in sorted(permissions.grants):
                senders = tuple(i for i in identities if permissions.permits(i, content))
                if senders:
                    rows.append(Grant(receiver, content, senders))
        return cls(tuple(rows))

    def inboxes(self) -> dict[str, frozenset[str]]:
        """Identity → the agents whose inboxes it may put on: whom it may address, and replies.

        An agent answers on its requester's inbox, so every grant opens both directions of
        its pair; which content may travel is the receiver's check.
        """
        pairs: dict[str, set[str]] = {}
        for row in self.rows:
            for sender in row.senders:
                pairs.setdefault(sender, set()).add(row.receiver)
                pairs.setdefault(row.receiver, set()).add(sender)
        return {who: frozenset(to - {who}) for who, to in pairs.items()}

    def markdown(self) -> str:
        """The table as Markdown: receiver, content kind, who may send it."""
        lines = ["| receiver | content | may be sent by |", "|---|---|---|"]
        lines += [f"| {r.receiver} | `{r.content}` | {', '.join(r.senders)} |" for r in self.rows]
        return "\n".join(lines) + "\n"


def merged(layers: Iterable[Mapping[str, Senders]]) -> dict[str, Senders]:
    """Grants of a class and its bases, the most derived last (it replaces a base's row)."""
    grants: dict[str, Senders] = {}
    for layer in layers:
        for content, senders in layer.items():
            grants[content] = tuple(senders)
    return grants


__all__ = ["AGENTS", "OPERATORS", "Grant", "PermissionTable", "Permissions", "merged"]
