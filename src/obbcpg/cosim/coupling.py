"""The coupling algorithms of the fixed-step master, one object each, in one table.

Communication point n is at t_n = start + n * step. A communication step is a sequence of
phases; in each, the inputs of the phase's instances are set from the outputs stored so
far, then each of them steps and its outputs are got. A coupling says:
- `phases(order)`: the phases of one step, as groups of instance names (from the
  scenario's connection-graph order);
- `initial_exchange`: whether the first step's inputs are set (from the outputs of
  initialisation) or keep their start values;
- `source_point(n)`: for the step from t_n, the communication point whose outputs a
  connected input gets when its source comes before it in the order (None: its start
  value) -- what the reference generator rebuilds without a master.

`COUPLINGS` is what the master runs, what a scenario's [experiment] may ask for
(`ALGORITHMS`, with `initial_exchange` choosing among the Jacobis: `coupling_of`) and
the coupling semantics a reference trace is written for (conformance.crosscheck). A new
coupling algorithm is one more entry in it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Coupling:
    """A coupling algorithm; the subclasses give its phases and source points."""

    tag: str  #: in a reference file's name, NAME_<tag>_ref.csv
    algorithm: str  #: as in a scenario's [experiment] algorithm (gauss-seidel, jacobi)
    initial_exchange: bool  #: the first step's inputs are set from the outputs of initialisation
    label: str  #: what `obbcpg check` calls its reference

    def phases(self, order: list[str]) -> list[list[str]]:
        raise NotImplementedError

    def source_point(self, n: int) -> int | None:
        raise NotImplementedError


class GaussSeidel(Coupling):
    """One phase per instance, in order: each gets the outputs its sources have just produced
    at t_n+1."""

    def phases(self, order: list[str]) -> list[list[str]]:
        return [[name] for name in order]

    def source_point(self, n: int) -> int | None:
        return n + 1


class Jacobi(Coupling):
    """One phase: every instance gets the outputs of t_n, then all step (the coupled signals
    arrive one step later than with Gauss-Seidel); without the initial exchange the first
    step runs on the inputs' start values (what fmpy's SSP master does)."""

    def phases(self, order: list[str]) -> list[list[str]]:
        return [list(order)]

    def source_point(self, n: int) -> int | None:
        return n if n > 0 or self.initial_exchange else None


#: Every coupling algorithm, the scenario's default first.
COUPLINGS: tuple[Coupling, ...] = (
    GaussSeidel("gauss_seidel", "gauss-seidel", True, "the Gauss-Seidel reference (the scenario's order)"),
    Jacobi("jacobi", "jacobi", True, "the Jacobi reference with initial exchange"),
    Jacobi("jacobi_noinit", "jacobi", False, "the Jacobi reference without initial exchange"),
)

#: The values of a scenario's [experiment] algorithm (docs/scenarios.md explains the one-step
#: delay of Jacobi).
ALGORITHMS = tuple(dict.fromkeys(c.algorithm for c in COUPLINGS))


def coupling_of(algorithm: str, initial_exchange: bool) -> Coupling:
    """The coupling of [experiment] `algorithm` and `initial_exchange` (an algorithm with one
    variant, as Gauss-Seidel, has no initial exchange to choose). ValueError for an unknown
    algorithm."""
    variants = [c for c in COUPLINGS if c.algorithm == algorithm]
    if not variants:
        raise ValueError(f"algorithm = {algorithm!r}: must be one of {', '.join(ALGORITHMS)}")
    return next((c for c in variants if c.initial_exchange == initial_exchange), variants[0])
