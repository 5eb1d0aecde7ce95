"""Every number the paper states, next to what the model gives (`obbcpg paper`).

Sections II.A-B and III.A-B: Table 1, Table 2, the h(.) example, Fig. 1 (SMER),
Fig. 2A (one OBB), Fig. 2B (its limit cycle from several starts) and Fig. 3 (a transition). Runs the exact arithmetic only.
"""

from __future__ import annotations

from dataclasses import dataclass
from decimal import Decimal
from fractions import Fraction

from ..core.params import EdgeParams, r_prime
from ..core.simulate import Trace, periodic_orbit, simulate
from ..core.smer import Smer
from ..core.topology import OBB

TABLE1_R = (3, 12)
TABLE1_M0 = ("0.66", "0.34")
TABLE2_R = (3, 3)
#: The update at which Table 2's new pattern starts: the state there is Table 2's initial value.
TRANSITION_UPDATE = 14
#: The paper's Fig. 2A period (15 s) over the model's (5 updates): one update lasts 3 s.
PAPER_SECONDS_PER_UPDATE = 3

DISCREPANCY = (
    "Fig. 2A: the paper reports a 15 s period with neuron i active 12 s; the printed equations "
    "give 5 updates with i active 4. The duty cycle (0.8) agrees; the period is 3x longer in the "
    "paper (3 = gcd(3, 12)): with one update = 3 s the numbers agree exactly. obbcpg follows the "
    "printed equations and exposes the duration of one update as `update_period` (s)."
)


@dataclass(frozen=True)
class Row:
    quantity: str
    paper: str
    model: str
    verdict: str


def decimal(value: object) -> str:
    """A number as the paper writes it: 3/100 -> 0.03; a non-terminating fraction stays a fraction."""
    x = Fraction(str(value))
    if any((x * 10**digits).denominator == 1 for digits in range(12)):
        return format(Decimal(x.numerator) / x.denominator, "f")
    return str(x)


def _row(quantity: str, paper: object, model: object) -> Row:
    same = Fraction(str(paper)) == Fraction(str(model))
    return Row(quantity, str(paper), decimal(model), "match" if same else "DIFFERS")


def steady_pattern(trace: Trace, start: int) -> tuple[int, Fraction, Fraction]:
    """(period in updates, duty of i, duty of j) of the firing sequence from `start` on."""
    seq = [tuple(row) for row in trace.v[start:].tolist()]
    for period in range(1, len(seq) // 3):
        if all(seq[n] == seq[n + period] for n in range(len(seq) - period)):
            one = seq[:period]
            return period, Fraction(sum(s[0] for s in one), period), Fraction(sum(s[1] for s in one), period)
    raise ValueError("no steady period found in the trace")


def fig2a_trace(updates: int = 40) -> Trace:
    return simulate(OBB, TABLE1_R, [TABLE1_M0], updates, exact=True)


def fig3_trace(updates: int = 40) -> Trace:
    return simulate(OBB, TABLE1_R, [TABLE1_M0], updates, {TRANSITION_UPDATE: TABLE2_R}, exact=True)


def rows() -> list[Row]:
    """The comparison table, computed afresh with exact arithmetic."""
    t1, t2 = EdgeParams.derive(*TABLE1_R), EdgeParams.derive(*TABLE2_R)
    fig2a = fig2a_trace()
    period, duty_i, duty_j = steady_pattern(fig2a, 20)
    state14 = fig2a.exact_M[TRANSITION_UPDATE][0]
    fig3 = fig3_trace()
    new_period, new_i, new_j = steady_pattern(fig3, 20)
    silent_i = next(k for k in range(TRANSITION_UPDATE, len(fig3.v)) if fig3.v[k, 0]) - TRANSITION_UPDATE
    smer_transient, smer_cycle = Smer(OBB, (3, 1), [(3, 0)]).cycle()
    secs = PAPER_SECONDS_PER_UPDATE
    return [
        _row("Table 1: weight of neuron i, w_ij = r_i/r'", "0.03", t1.w_ab),
        _row("Table 1: weight of neuron j, w_ji = r_j/r'", "0.12", t1.w_ba),
        _row("Table 1: threshold theta_i = r_i/f_ij", "0.25", t1.theta_a),
        _row("Table 1: threshold theta_j = 1 - theta_i", "0.75", t1.theta_b),
        _row("Sec. II.B: h(max(77, 463))", 1000, r_prime(77, 463)),
        _row("Table 2: new weight of neuron i", "0.3", t2.w_ab),
        _row("Table 2: new weight of neuron j", "0.3", t2.w_ba),
        _row("Table 2: new threshold theta_i", 1, t2.theta_a),
        _row("Table 2: new threshold theta_j", 0, t2.theta_b),
        _row(f"Table 2: initial M_i of the new pattern (state at update {TRANSITION_UPDATE})", "0.24", state14[0]),
        _row(f"Table 2: initial M_j of the new pattern (state at update {TRANSITION_UPDATE})", "0.76", state14[1]),
        _row("Fig. 2A: duty cycle of neuron i", "0.8", duty_i),
        _row("Fig. 3: duty cycle of neuron j before the transition", "0.2", duty_j),
        Row("Fig. 2A: steady period", "15 s", f"{period} updates (= {period * secs} s at {secs} s/update)",
            "x3 time scale, see note" if period * secs == 15 else "DIFFERS"),
        Row("Fig. 2A: neuron i active per period", "12 s",
            f"{int(duty_i * period)} updates (= {int(duty_i * period) * secs} s)",
            "x3 time scale, see note" if duty_i * period * secs == 12 else "DIFFERS"),
        _row("Fig. 3: duty cycle of neuron i after the transition", "0.5", new_i),
        _row("Fig. 3: duty cycle of neuron j after the transition", "0.5", new_j),
        Row("Fig. 3: self-organisation before the new pattern", "11 s (command at 40 s, new pattern at 51 s)",
            f"i silent {silent_i} updates after the command (= {silent_i * secs} s), then i, j alternate",
            "qualitative: a delay, shorter in the model"),
        _row("Fig. 1: orientations in one SMER cycle (r = 3, 1)", 4, len(smer_cycle)),
        _row("Fig. 1: times node i is a sink per cycle", 1, sum(0 in s for s in smer_cycle)),
        _row("Fig. 1: times node j is a sink per cycle", 3, sum(1 in s for s in smer_cycle)),
    ] + ([] if smer_transient == 0 else [Row("Fig. 1: SMER transient", "0", str(smer_transient), "DIFFERS")])


def format_table(table: list[Row]) -> str:
    head = Row("quantity", "paper", "model", "verdict")
    widths = [max(len(getattr(r, f)) for r in [head, *table]) for f in ("quantity", "paper", "model", "verdict")]
    lines = []
    for n, r in enumerate([head, *table]):
        cells = (r.quantity, r.paper, r.model, r.verdict)
        lines.append(" | ".join(c.ljust(w) for c, w in zip(cells, widths)).rstrip())
        if n == 0:
            lines.append("-|-".join("-" * w for w in widths))
    return "\n".join(lines)


#: Fig. 2B's initial potentials M_i(0) (M_j(0) = 1 - M_i(0)): Table 1's 0.66 and others on
#: its lattice (multiples of 1/r' = 0.03), from both sides of the threshold theta_i = 0.25.
FIG2B_STARTS = ("0.03", "0.15", "0.45", "0.66", "0.81", "0.99")


@dataclass(frozen=True)
class Fig2bRun:
    """One trajectory of Fig. 2B: its start, the updates before it is on the cycle, the cycle."""

    start: str  #: M_i(0), as written
    trace: Trace  #: exact run, long enough to show the transient and two cycles
    transient: int  #: updates before the state first lies on the limit cycle
    cycle: frozenset  #: the exact (M_i, M_j) states of the cycle


def fig2b_runs(starts=FIG2B_STARTS) -> list[Fig2bRun]:
    """The OBB of Table 1 (r = 3, 12) from each M_i(0) in `starts`, in exact arithmetic."""
    runs = []
    for start in starts:
        pair = (start, str(1 - Fraction(start)))
        orbit = periodic_orbit(OBB, TABLE1_R, [pair])
        trace = simulate(OBB, TABLE1_R, [pair], orbit.transient + 2 * orbit.period, exact=True)
        cycle = frozenset(m[0] for m in trace.exact_M[orbit.transient: orbit.transient + orbit.period])
        runs.append(Fig2bRun(start, trace, orbit.transient, cycle))
    return runs


def format_fig2b(runs: list[Fig2bRun]) -> str:
    """One line per start: updates to reach the cycle; and whether every run ends on the same one."""
    lines = ["Fig. 2B: OBB of Table 1 (r = 3, 12) from several starts (M_j(0) = 1 - M_i(0)), exact arithmetic"]
    for run in runs:
        lines.append(f"  M_i(0) = {run.start:<5} reaches the limit cycle after {run.transient:>2} update{'' if run.transient == 1 else 's'}")
    cycle = runs[0].cycle
    states = ", ".join(decimal(m[0]) for m in sorted(cycle)[:8]) + (", ..." if len(cycle) > 8 else "")
    same = all(run.cycle == cycle for run in runs)
    lines.append(f"  limit cycle ({len(cycle)} updates, M_i in {{{states}}}): "
                 + ("identical for all starts" if same else "NOT the same for all starts"))
    return "\n".join(lines)
