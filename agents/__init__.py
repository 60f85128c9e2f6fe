"""Robotopia's agent platform: JADE-style agents in separate processes, talking FIPA-ACL over Zenoh.

    from agents import Agent, CyclicBehaviour, Message, Performative, Template
"""

from agents.acl import BusError, Message, Performative, new_id
from agents.agent import Agent, AgentNotRunning
from agents.behaviours import (
    Behaviour,
    CyclicBehaviour,
    FSMBehaviour,
    FSMError,
    OneShotBehaviour,
    ParallelBehaviour,
    SequentialBehaviour,
    TickerBehaviour,
    WakerBehaviour,
)
from agents.directory import Directory, DirectoryEvent, ServiceDescription
from agents.ontology import ContentError, Ontology
from agents.presence import Presence, PresenceEvent
from agents.runner import AgentSpec, run_agents
from agents.template import Template
from agents.transport import DEFAULT_ROUTER, Bus, ZenohOptions

__all__ = [
    "DEFAULT_ROUTER", "Agent", "AgentNotRunning", "AgentSpec", "Behaviour", "Bus", "BusError",
    "ContentError", "CyclicBehaviour", "Directory", "DirectoryEvent", "FSMBehaviour", "FSMError",
    "Message", "OneShotBehaviour", "Ontology", "ParallelBehaviour", "Performative", "Presence",
    "PresenceEvent", "SequentialBehaviour", "ServiceDescription", "Template", "TickerBehaviour",
    "WakerBehaviour", "ZenohOptions", "new_id", "run_agents",
]
