"""`obbcpg paper`: every number the paper states, and a broken model caught by it."""

from fractions import Fraction


from obbcpg import cli
from obbcpg.analysis import paper
from obbcpg.core import params


def test_paper_command_prints_table_and_writes_pictures(tmp_path, capsys):
    assert cli.main(["paper", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert [cell.strip() for cell in out.splitlines()[0].split("|")] == ["quantity", "paper", "model", "verdict"]
    assert "DIFFERS" not in out
    assert "15 s" in out and "5 updates (= 15 s at 3 s/update)" in out and "3 = gcd(3, 12)" in out
    assert "identical for all starts" in out and "M_i(0) = 0.99  reaches the limit cycle after 21 updates" in out
    for name in ("fig2a_obb.png", "fig3_transition.png", "fig2b_state_space.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_every_row_has_a_verdict_and_exact_matches_are_matches():
    rows = paper.rows()
    assert len(rows) >= 20
    assert {r.verdict for r in rows} <= {"match", "x3 time scale, see note", "qualitative: a delay, shorter in the model"}
    assert sum(r.verdict == "match" for r in rows) >= 17


def test_a_deliberately_wrong_r_prime_is_caught(monkeypatch):
    """r' from min instead of max: the paper comparison must flag it."""
    monkeypatch.setattr(params, "r_prime", lambda a, b: 10 ** len(str(min(a, b))))
    rows = {r.quantity: r for r in paper.rows()}
    assert rows["Table 1: weight of neuron i, w_ij = r_i/r'"].verdict == "DIFFERS"
    assert rows["Table 1: weight of neuron j, w_ji = r_j/r'"].verdict == "DIFFERS"


def test_paper_exit_code_is_1_when_a_number_differs(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(params, "r_prime", lambda a, b: 10 ** len(str(min(a, b))))
    assert cli.main(["paper", "--out", str(tmp_path)]) == 1
    assert "DIFFERS" in capsys.readouterr().out


def test_fig2b_every_start_ends_on_the_same_exact_cycle():
    """Table 1's OBB from six starts: the exact states of the final cycle are the same for all."""
    runs = paper.fig2b_runs()
    assert len(runs) >= 5
    cycle = frozenset((Fraction(n, 100), Fraction(100 - n, 100)) for n in (24, 27, 30, 33, 36))
    assert [run.cycle for run in runs] == [cycle] * len(runs)
    assert [run.transient for run in runs] == [2, 1, 3, 10, 15, 21]
    for run in runs:  # from the transient on: period 5, neuron i firing 4 of the 5 updates
        fired = run.trace.v[run.transient:, 0].tolist()
        assert fired[:5] == fired[5:10] and sum(fired[:5]) == 4
