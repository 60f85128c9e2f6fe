"""The RoleManager's core: the role distribution of thesis §4.2.2 (see :mod:`institution.roles.solver`)."""

from institution.roles.explain import Explanation, Infeasible
from institution.roles.solver import DEFAULT_READING, Assignment, RoleAssignment, solve

__all__ = ["DEFAULT_READING", "Assignment", "Explanation", "Infeasible", "RoleAssignment", "solve"]
