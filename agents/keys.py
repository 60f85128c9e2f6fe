"""The Zenoh key space of a run, documented once (``docs/wire.md``).

Every key of run ``<run>`` lives under ``robotopia/<run>/``:

* ``acl/<agent>``                      an agent's inbox (ACL messages, JSON)
* ``errors``                           payloads an agent rejected, and why (JSON)
* ``presence/<agent>``                 liveliness token of a live agent
* ``df/<service-type>/<agent>/<name>`` a registered service: a liveliness
  token (alive or gone) and a queryable answering its description (JSON)
"""

from __future__ import annotations

import re

ROOT = "robotopia"

# A name is one Zenoh key chunk: no separators, wildcards or verbatim markers.
NAME_PATTERN = r"^[A-Za-z0-9_.@:+=-]+$"
NAME_RULE = "use letters, digits and . _ - @ : + = (no '/', '*', '$', '?', '#' or spaces)"
_NAME = re.compile(NAME_PATTERN)


def check_name(name: str, what: str = "name") -> str:
    """Return ``name`` if it can stand as one key chunk, else raise ``ValueError``."""
    if not isinstance(name, str) or not _NAME.match(name):
        raise ValueError(f"{what} {name!r} is not usable as a key chunk: {NAME_RULE}")
    return name


def run_prefix(run_id: str) -> str:
    return f"{ROOT}/{check_name(run_id, 'run id')}"


def inbox(run_id: str, agent: str) -> str:
    return f"{run_prefix(run_id)}/acl/{check_name(agent, 'agent name')}"


def all_inboxes(run_id: str) -> str:
    return f"{run_prefix(run_id)}/acl/*"


def errors(run_id: str) -> str:
    return f"{run_prefix(run_id)}/errors"


def presence(run_id: str, agent: str | None = None) -> str:
    return f"{run_prefix(run_id)}/presence/{'*' if agent is None else check_name(agent, 'agent name')}"


def service(run_id: str, service_type: str | None, agent: str | None, name: str | None) -> str:
    """``df/<type>/<agent>/<name>``; ``None`` parts become ``*`` for searches."""
    parts = [
        "*" if part is None else check_name(part, what)
        for part, what in ((service_type, "service type"), (agent, "agent name"), (name, "service name"))
    ]
    return f"{run_prefix(run_id)}/df/{'/'.join(parts)}"


def last_chunk(key: str) -> str:
    return key.rsplit("/", 1)[-1]
