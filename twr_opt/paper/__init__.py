"""The paper's case (Noga §6) and its checks: the run, the round trip, the printed equations,
the audit and the paper's claims.

Builds on ``model`` and ``path``.
"""

__all__ = []
