"""FIPA interaction protocols, initiator and responder sides.

* :mod:`agents.protocols.request`      — FIPA-Request (SC00026)
* :mod:`agents.protocols.contract_net` — FIPA-Contract-Net (SC00029)
* :mod:`agents.protocols.subscribe`    — FIPA-Subscribe (SC00035)
"""

from agents.protocols.common import Failed, NotUnderstood, ProtocolError, ProtocolTimeout, Refuse, Refused
from agents.protocols.contract_net import ContractNetResponder, ContractNetResult, contract_net
from agents.protocols.request import RequestResponder, request
from agents.protocols.subscribe import SubscribeResponder, Subscription, subscribe

__all__ = [
    "ContractNetResponder", "ContractNetResult", "Failed", "NotUnderstood", "ProtocolError",
    "ProtocolTimeout", "Refuse", "Refused", "RequestResponder", "SubscribeResponder", "Subscription",
    "contract_net", "request", "subscribe",
]
