"""The path's joints in the NLP: what a node is, seen from each of the segments it joins.

At a joint the route's conditions may change (a grade, a speed limit, a friction:
``conditions.py``) and the path's curvature may jump (a line into an arc), and with it
the torques (the heading's second derivative jumps). A node there is seen from two
sides: from the segment it closes, on that segment's grade and, where the curvature
jumps, with that segment's coefficients (``PathModel.before_values``); from the
segment it opens, on its grade with the node's own (``PathModel.node_values``).

- An evaluation point at such a node takes the side of its own interval.
- A quadrature that shares the node between two intervals (trapezoidal,
  Hermite-Simpson) weighs it for the interval before on that interval's side
  (``quadrature_sides``).
- The limits hold at the node on both sides (``missing_sides``).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from .collocation.base import Collocation
from .conditions import RouteConditions, differ
from .path_model import PathModel

__all__ = ["JointSides"]


class JointSides:
    """The joints of one transcription: ``model``'s nodes on ``conditions``' segments,
    ``interval_segment`` the segment of each interval, ``collocation`` its points."""

    def __init__(self, model: PathModel, conditions: RouteConditions, interval_segment: np.ndarray,
                 collocation: Collocation):
        self.model, self.conditions, self.collocation = model, conditions, collocation
        self.interval_segment = interval_segment
        p_nodes = model.p_nodes
        # (node, segment before, segment after) of every inner joint of the path
        self.joints = []
        for k in range(1, conditions.breakpoints.size - 1):
            j = int(np.argmin(np.abs(p_nodes - conditions.breakpoints[k])))
            self.joints.append((j, int(interval_segment[j - 1]), int(interval_segment[j])))

    def steps(self) -> np.ndarray:
        """Whether the dynamics jump at each node (N+1,): the curvature, or the grade."""
        found = np.zeros(self.model.p_nodes.size, dtype=bool)
        found[self.model.jump_nodes] = True
        grades = self.conditions.grades
        for j, before, after in self.joints:
            found[j] |= differ(grades[before], grades[after])
        return found

    def table(self, par: dict):
        """The node outputs' coefficients, a column each: the nodes' own (``node_model``),
        then the segment's before each curvature jump (``joint_model``)."""
        own = par["node_model"]
        return ca.horzcat(own, par["joint_model"]) if "joint_model" in par else own

    def columns(self, nodes, segments) -> np.ndarray:
        """The columns of ``table`` of ``nodes`` as seen from ``segments`` (one each): where
        the curvature jumps at a node, the values before it for the segment it closes;
        else the node's own."""
        nodes = np.asarray(nodes, dtype=int)
        found = nodes.copy()
        for i, j in enumerate(self.model.jump_nodes):
            closing = (nodes == j) & (np.asarray(segments) == self.interval_segment[j - 1])
            found[closing] = self.model.N + 1 + i
        return found

    def outputs(self, par: dict, nodes, segments, dp, ddp) -> dict:
        """The outputs at ``nodes`` seen from ``segments``, on their grades, with speeds ``dp``
        and accelerations ``ddp`` there (rows)."""
        grade = self.conditions.grade_rows(np.asarray(segments, dtype=int), par["gamma"])
        return self.model.at_nodes(self.table(par), self.columns(nodes, segments), dp, ddp, grade)

    def quadrature_sides(self, par: dict) -> list[tuple]:
        """``(weight, outputs before, outputs after)`` at each node where the grade changes or
        the curvature jumps and the quadrature shares the node between its intervals
        (``Collocation.closing_weight``): the node is an evaluation point on the segment after
        it, and the interval before weighs it by ``weight`` on its own side (else a slow last
        interval before a downhill joint would count its end's torque as the downhill one)."""
        col, steps = self.collocation, self.steps()
        sides = []
        for j, before, after in self.joints:
            weight = col.closing_weight(j - 1) if 0 < j < col.N else None
            if weight is None or not steps[j]:
                continue
            at = [self.outputs(par, [j], [segment], col.X[1, j], col.U[0, j]) for segment in (before, after)]
            sides.append((weight, *at))
        return sides

    def missing_sides(self, boundary_nodes: int) -> list[tuple[int, int]]:
        """``(node, segment)`` of each side of a joint whose limits no evaluation point meets:
        joints where the conditions change or the curvature jumps (the outputs do);
        ``boundary_nodes``, the first nodes the limits are imposed at already (the
        interval they open)."""
        changes = {k for k, _ in self.conditions.joint_changes()}
        found = []
        for k, (j, before, after) in enumerate(self.joints, start=1):
            if k in changes or j in self.model.jump_nodes:
                missing = {before, after} - self._covered(j, j < boundary_nodes)
                found += [(j, segment) for segment in sorted(missing)]
        return found

    def _covered(self, j: int, with_nodes: bool) -> set[int]:
        """The segments whose side the limits already meet at node ``j``: those of the
        evaluation points there (an interval's first point opens it, a Radau interval's
        last closes the one before) and, ``with_nodes``, of the node's own columns (the
        interval it opens)."""
        col = self.collocation
        at = ((col.interval == j) & (col.fraction == 0.0)) | ((col.interval == j - 1) & (col.fraction == 1.0))
        covered = {int(s) for s in self.interval_segment[col.interval[at]]}
        if with_nodes:
            covered.add(int(self.interval_segment[min(j, col.N - 1)]))
        return covered
