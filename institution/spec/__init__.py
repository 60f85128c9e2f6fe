"""Organisational specifications: a superset of Moise's format, with Robotopia's scenes and contexts.

``institution.spec.model`` is the typed object; its four parts (SS, SF, SC, SN)
serialise separately so that the Supervisor can send each manager its own.
"""
