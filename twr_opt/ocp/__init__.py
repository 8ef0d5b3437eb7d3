"""Optimal velocity profiles along a path: the objective spec, collocation, the problem, results.

``spec`` says what each objective needs; ``path_dynamics`` and
``path_model`` give the robot on its path (the latter as numbers for the
NLP); ``collocation`` transcribes (one class per scheme family);
``transcription`` builds the NLP (``joints`` the nodes at the path's joints);
``problem`` solves it (warm, then cold); ``postprocess`` turns a solution into an
``OptimalProfile``, ``judge`` gives its verdict;
``topp_reference`` runs TOPP-RA on the same model for comparison.
"""

from .collocation import DEFAULT_SCHEME, SCHEME_NAMES, Collocation, Scheme, make_collocation
from .path_dynamics import PathDynamics
from .problem import VelocityProfileProblem
from .result import OptimalProfile, Overshoot
from .spec import DEFAULT_LIMITS, LIMITS, OBJECTIVES

__all__ = ["Collocation", "make_collocation", "Scheme", "SCHEME_NAMES", "DEFAULT_SCHEME",
           "PathDynamics", "VelocityProfileProblem", "OBJECTIVES", "LIMITS", "DEFAULT_LIMITS",
           "OptimalProfile", "Overshoot"]
