"""Weighted decision matrix for choosing the amplifier type (thesis 2.1, Table 2.1).

Each alternative gets a score per criterion (thesis: 1 worst to 5 best); the total is the
weighted sum. The built-in example is Table 2.1 with equal weights. As printed, Table 2.1's
Scott-Russel total (16) does not match its scores (4 + 4 + 5 + 5 = 18); the ranking (bridge
first, 19) is unchanged. The caption says "three alternatives" for five.

TOML format::

    criteria = ["Range of Motion", "Precision"]
    weights = [1.0, 2.0]            # optional, default all 1
    [scores]
    "Bridge Type" = [4, 5]
    "Moonie" = [5, 3]
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .._errors import ParameterError
from .._frozen import frozen
from .._toml import read_toml
from .._validate import check_finite

__all__ = ["THESIS_DECISION", "DecisionMatrix", "DecisionResult", "load_decision_toml"]


@frozen
class DecisionResult:
    """Totals of a decision matrix, best first.

    Attributes
    ----------
    ranking : tuple of str
        Alternatives sorted by total, highest first (ties keep the input order).
    totals : dict
        Alternative -> weighted total.
    normalised : dict
        Alternative -> total / (sum of weights x best possible score), in [0, 1].
    """

    ranking: tuple[str, ...]
    totals: dict
    normalised: dict

    @property
    def best(self) -> str:
        """The alternative ranked first."""
        return self.ranking[0]


@frozen
class DecisionMatrix:
    """Criteria, weights and scores (alternatives x criteria).

    Attributes
    ----------
    criteria : tuple of str
        Names of the criteria.
    weights : tuple of float
        One per criterion, >= 0, not all zero.
    alternatives : tuple of str
        Names of the alternatives (amplifier types).
    scores : tuple of tuple of float
        ``scores[i][j]`` is alternative i's score on criterion j.
    max_score : float
        Best possible score (thesis: 5), for the normalised totals.
    """

    criteria: tuple[str, ...]
    weights: tuple[float, ...]
    alternatives: tuple[str, ...]
    scores: tuple[tuple[float, ...], ...]
    max_score: float = 5.0

    def __post_init__(self) -> None:
        n = len(self.criteria)
        if n == 0:
            raise ParameterError("criteria", list(self.criteria), "at least one criterion")
        if len(self.weights) != n:
            raise ParameterError("weights", list(self.weights), f"{n} values (one per criterion)")
        for i, w in enumerate(self.weights):
            if check_finite(f"weights[{i}]", w) < 0:
                raise ParameterError(f"weights[{i}]", w, ">= 0")
        if sum(self.weights) <= 0:
            raise ParameterError("weights", list(self.weights), "not all zero")
        if len(self.alternatives) == 0:
            raise ParameterError("scores", "{}", "at least one alternative")
        if len(self.scores) != len(self.alternatives):
            raise ParameterError("scores", len(self.scores), f"{len(self.alternatives)} rows")
        for alt, row in zip(self.alternatives, self.scores, strict=True):
            if len(row) != n:
                raise ParameterError(f"scores.{alt}", list(row), f"{n} scores (one per criterion)")
            for j, v in enumerate(row):
                v = check_finite(f"scores.{alt}[{j}]", v)
                if not 0 <= v <= self.max_score:
                    raise ParameterError(f"scores.{alt}[{j}]", v, f"[0, {self.max_score:g}]")

    def evaluate(self) -> DecisionResult:
        """Weighted totals and ranking.

        Returns
        -------
        DecisionResult
            Ranking (highest total first, ties in the input order), totals, normalised totals.

        Examples
        --------
        Table 2.1 with the Scott-Russel total recomputed (the thesis prints 16 for 4+4+5+5):

        >>> from piezostage.design import THESIS_DECISION
        >>> res = THESIS_DECISION.evaluate()
        >>> res.best, res.totals["Bridge Type"], res.totals["Scott Russel"]
        ('Bridge Type', 19.0, 18.0)
        """
        S = np.asarray(self.scores, dtype=float)
        w = np.asarray(self.weights, dtype=float)
        tot = S @ w
        order = np.argsort(-tot, kind="stable")
        best_possible = self.max_score * w.sum()
        return DecisionResult(
            ranking=tuple(self.alternatives[i] for i in order),
            totals={a: float(v) for a, v in zip(self.alternatives, tot, strict=True)},
            normalised={a: float(v / best_possible)
                        for a, v in zip(self.alternatives, tot, strict=True)},
        )


THESIS_DECISION = DecisionMatrix(
    criteria=("Range of Motion", "Precision", "Ease of Fabrication", "Design Effort"),
    weights=(1.0, 1.0, 1.0, 1.0),
    alternatives=("Scott Russel", "Moonie", "Bridge Type", "Bimorph Based", "Pyramid"),
    scores=((4, 4, 5, 5), (5, 3, 5, 3), (4, 5, 5, 5), (5, 3, 5, 1), (5, 3, 4, 1)),
)
"""Table 2.1 (equal weights); printed totals 16, 16, 19, 14, 13 (the first should be 18)."""

THESIS_PRINTED_TOTALS = {"Scott Russel": 16, "Moonie": 16, "Bridge Type": 19,
                         "Bimorph Based": 14, "Pyramid": 13}


def load_decision_toml(path: str | Path) -> DecisionMatrix:
    """Read a decision matrix from TOML (format in the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The TOML file (``criteria``, optional ``weights`` and ``max_score``, a ``[scores]``
        table of ``alternative = [score, ...]``).

    Returns
    -------
    DecisionMatrix

    Raises
    ------
    ParameterError
        A missing or malformed file, an unknown key, or a value out of range.
    """
    doc = read_toml(path, name="--config", tables=("criteria", "weights", "scores", "max_score"))
    if "criteria" not in doc or "scores" not in doc:
        raise ParameterError(f"{path}", "missing criteria/scores", "both 'criteria' and [scores]")
    criteria = tuple(str(c) for c in doc["criteria"])
    weights = tuple(float(w) for w in doc.get("weights", [1.0] * len(criteria)))
    scores = doc["scores"]
    if not isinstance(scores, dict):
        raise ParameterError(f"{path}: scores", type(scores).__name__, "a table of name = [..]")
    return DecisionMatrix(criteria=criteria, weights=weights,
                          alternatives=tuple(scores),
                          scores=tuple(tuple(row) for row in scores.values()),
                          max_score=float(doc.get("max_score", 5.0)))
