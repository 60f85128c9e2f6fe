"""The institution: the organisational model (``institution.spec``) and the agents that run it."""
