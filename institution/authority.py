"""Authority links: who may give orders to whom (SS links of type ``authority``).

In the thesis only the supervisor may give orders to the robots. A link from
role A to role B also binds the roles that extend A and B (Moise's
inheritance), in both directions when it is bi-directional.
"""

from __future__ import annotations

from collections.abc import Iterable

from institution.spec.model import StructuralSpec


def lineage(ss: StructuralSpec, role: str) -> set[str]:
    """``role`` and every role it extends, transitively (cycles are the validator's business)."""
    seen, todo = set(), [role]
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        definition = ss.roles.get(current)
        todo += definition.extends if definition else []
    return seen


def may_order(ss: StructuralSpec, sender_roles: Iterable[str], receiver_roles: Iterable[str]) -> tuple[bool, str]:
    """Whether an agent playing ``sender_roles`` has authority over one playing ``receiver_roles``, and why."""
    senders = {r: lineage(ss, r) for r in sender_roles}
    receivers = {r: lineage(ss, r) for r in receiver_roles}
    links = [link for group in (ss.root.walk() if ss.root else []) for link in group.links
             if link.type == "authority"]
    for sender, sender_line in senders.items():
        for receiver, receiver_line in receivers.items():
            for link in links:
                forward = link.source in sender_line and link.target in receiver_line
                backward = link.bidirectional and link.target in sender_line and link.source in receiver_line
                if forward or backward:
                    return True, f"authority link {link.source} -> {link.target} ({sender} over {receiver})"
    if not senders:
        return False, "the sender plays no role"
    return False, (f"no authority link from any of {sorted(senders)} to any of {sorted(receivers) or ['(no role)']}")
