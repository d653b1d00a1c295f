"""The analysis step: which basis families carry the valve's mapping.

A network whose hidden layer holds units of every family (see
:mod:`valvewatch.model.families`) is fitted to the one-step mapping
``x[k] -> y[k]`` by forward orthogonal least squares: units enter one at a
time, each time the unit that most reduces the remaining error, until the
error stops falling or ``max_terms`` units are in. The **share** of a family
is its error-reduction ratio: the fraction of the output variance explained
by the family's selected units, divided by the fraction explained by all
selected units (so shares sum to 1). It is the measure the families are
ranked by. The table also gives the **weight share** of each family in the
final least-squares fit, ``sum |w_i| * std(phi_i)`` over the family's
units, normalised to sum to 1 (the paper's "observe the output weights").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .families import family_blocks

__all__ = ["AnalysisResult", "FamilyShare", "analyse"]


@dataclass(frozen=True)
class FamilyShare:
    """One row of the analysis table.

    Attributes
    ----------
    family : str
        Family name.
    units : int
        Units of the family offered to the analysis network.
    selected : int
        Units of the family that the forward selection took in.
    share : float
        Error-reduction share (0..1; the ranking measure).
    weight_share : float
        Output-weight share ``sum |w_i| std(phi_i)`` (0..1).
    """

    family: str
    units: int
    selected: int
    share: float
    weight_share: float


@dataclass(frozen=True)
class AnalysisResult:
    """The analysis table, ranked by share, and the dominant families.

    Attributes
    ----------
    rows : tuple of FamilyShare
        One row per family, largest share first.
    dominant : tuple of str
        Families whose share is at least ``threshold``.
    explained : float
        Fraction of the output variance the selected units explain (one-step).
    threshold : float
        Share at or above which a family counts as dominant.
    measure : str
        Name of the ranking measure.
    """

    rows: tuple[FamilyShare, ...]
    dominant: tuple[str, ...]
    explained: float
    threshold: float
    measure: str = "error-reduction ratio (forward orthogonal least squares)"

    def share(self, family: str) -> float:
        """Share of ``family`` (0 if it is not in the table)."""
        for r in self.rows:
            if r.family == family:
                return r.share
        return 0.0

    def to_dict(self) -> dict[str, object]:
        return {
            "rows": [
                {
                    "family": r.family,
                    "units": r.units,
                    "selected": r.selected,
                    "share": r.share,
                    "weight_share": r.weight_share,
                }
                for r in self.rows
            ],
            "dominant": list(self.dominant),
            "explained": self.explained,
            "threshold": self.threshold,
            "measure": self.measure,
        }

    @classmethod
    def from_dict(cls, d: dict[str, object]) -> AnalysisResult:
        rows = tuple(
            FamilyShare(
                family=str(r["family"]),
                units=int(r["units"]),
                selected=int(r["selected"]),
                share=float(r["share"]),
                weight_share=float(r["weight_share"]),
            )
            for r in d["rows"]  # type: ignore[attr-defined]
        )
        return cls(
            rows=rows,
            dominant=tuple(str(x) for x in d["dominant"]),  # type: ignore[attr-defined]
            explained=float(d["explained"]),  # type: ignore[arg-type]
            threshold=float(d["threshold"]),  # type: ignore[arg-type]
            measure=str(d.get("measure", cls.measure)),
        )

    def format(self) -> str:
        """The table as text."""
        lines = [f"{'family':<12}{'units':>6}{'selected':>10}{'share':>9}{'weights':>9}"]
        for r in self.rows:
            mark = "  dominant" if r.family in self.dominant else ""
            lines.append(
                f"{r.family:<12}{r.units:>6}{r.selected:>10}{100 * r.share:>8.2f}%"
                f"{100 * r.weight_share:>8.2f}%{mark}"
            )
        lines.append(f"one-step variance explained: {100 * self.explained:.4f} %")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.format()


def _forward_ols(
    phi: NDArray[np.float64], t: NDArray[np.float64], max_terms: int, min_err: float
) -> tuple[list[int], list[float]]:
    """Greedy forward selection by error-reduction ratio (modified Gram-Schmidt)."""
    w = phi - phi.mean(axis=0)
    r = t - t.mean()
    sst = float(r @ r)
    if sst <= 0:
        return [], []
    norms = np.einsum("ij,ij->j", w, w)
    alive = norms > 1e-12 * max(float(norms.max(initial=0.0)), 1e-300)
    chosen: list[int] = []
    errs: list[float] = []
    for _ in range(min(max_terms, phi.shape[1])):
        num = (w.T @ r) ** 2
        with np.errstate(divide="ignore", invalid="ignore"):
            err = np.where(alive, num / np.where(alive, norms, 1.0) / sst, -1.0)
        j = int(np.argmax(err))
        if err[j] < min_err:
            break
        q = w[:, j] / np.sqrt(norms[j])
        chosen.append(j)
        errs.append(float(err[j]))
        r = r - q * (q @ r)
        w = w - np.outer(q, q @ w)
        norms = np.einsum("ij,ij->j", w, w)
        alive[j] = False
        alive &= norms > 1e-10 * np.maximum(np.einsum("ij,ij->j", phi, phi), 1e-300)
    return chosen, errs


def analyse(
    xs: NDArray[np.float64],
    t: NDArray[np.float64],
    rng: np.random.Generator,
    *,
    units_per_family: int = 10,
    max_terms: int = 40,
    min_err: float = 1e-7,
    threshold: float = 0.05,
) -> AnalysisResult:
    """Fit the mixed-family analysis network and rank the families.

    Parameters
    ----------
    xs : ndarray of shape (m, d)
        Standardised regressors (measured lagged outputs).
    t : ndarray of shape (m,)
        Targets ``y[k]``.
    rng : numpy.random.Generator
        Source of the families' random internal parameters.
    units_per_family : int
        Units of each random family.
    max_terms : int
        Most units the forward selection takes in.
    min_err : float
        Stop when the best remaining unit explains less than this fraction of the variance.
    threshold : float
        Share at or above which a family is dominant.

    Returns
    -------
    AnalysisResult
    """
    blocks = family_blocks(xs, rng, units_per_family=units_per_family)
    names = list(blocks)  # every family, in the order of FAMILY_CLASSES
    phi = np.column_stack([blocks[f] for f in names])
    owner = np.concatenate([[i] * blocks[f].shape[1] for i, f in enumerate(names)])
    chosen, errs = _forward_ols(phi, t, max_terms, min_err)
    total = sum(errs)
    share = np.zeros(len(names))
    for j, e in zip(chosen, errs, strict=True):
        share[owner[j]] += e
    share = share / total if total > 0 else share
    wshare = np.zeros(len(names))
    if chosen:
        a = np.column_stack([np.ones(len(t)), phi[:, chosen]])
        coef = np.linalg.lstsq(a, t, rcond=None)[0][1:]
        contrib = np.abs(coef) * phi[:, chosen].std(axis=0)
        for j, c in zip(chosen, contrib, strict=True):
            wshare[owner[j]] += c
        if wshare.sum() > 0:
            wshare = wshare / wshare.sum()
    counts = np.bincount(owner[chosen], minlength=len(names)) if chosen else np.zeros(len(names))
    rows = [
        FamilyShare(
            family=f,
            units=int(blocks[f].shape[1]),
            selected=int(counts[i]),
            share=float(share[i]),
            weight_share=float(wshare[i]),
        )
        for i, f in enumerate(names)
    ]
    rows.sort(key=lambda r: -r.share)
    dominant = tuple(r.family for r in rows if r.share >= threshold)
    return AnalysisResult(
        rows=tuple(rows), dominant=dominant, explained=float(total), threshold=threshold
    )
