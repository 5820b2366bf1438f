"""`railwind bench`: every benchmark at its smallest size fills every row; a benchmark that measured
nothing is one line of error, not a traceback. No test here depends on a timing."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from railwind_ros import cli
from railwind_ros.bench import BenchError, Row, Stat, suite

# the rows the issues ask for (issue 15, Deliver 1); `policies` rows are named by their module
REQUIRED = {"gust_batch", "gust_stream", "qsa_vectorised", "mbs_realtime_factor", "daf_study_wall", "replay",
            "latency_median", "latency_p99", "graph_peak_memory", "startup_help", "startup_version", "startup_qsa"}


@pytest.mark.ros
def test_every_benchmark_at_smallest_size_fills_every_row(tmp_path):
    out = tmp_path / "bench.json"
    p = subprocess.run([sys.executable, "-m", "railwind_ros.cli", "bench", "--size", "smoke", "--json", str(out)],
                       capture_output=True, text=True, timeout=900, check=False)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    assert "Traceback" not in p.stderr
    rows = json.loads(out.read_text(), parse_constant=lambda c: pytest.fail(f"not strict JSON: {c}"))
    names = {r["name"] for r in rows}
    assert names >= REQUIRED, sorted(REQUIRED - names)
    assert any(n.startswith("load_") for n in names)
    assert any(n.startswith("load_") and n.endswith("_sites_lag_p99") for n in names)  # issue 14, item 4: wayside
    assert any(n.startswith("load_") and n.endswith("_two_processes_lag_p99") for n in names)
    assert any(n.startswith("replay_x") and n.endswith("_loss") for n in names)
    assert {r["benchmark"] for r in rows} == set(suite.BENCHMARKS)  # every benchmark gave rows
    for r in rows:
        for key in ("ours", "baseline", "ratio"):
            v = r[key]
            assert isinstance(v, (int, float)), (r["name"], key, v)
            assert math.isfinite(v), (r["name"], key, v)
            assert v > 0, (r["name"], key, v)
        assert r["ratio"] == pytest.approx(r["ours"] / r["baseline"])
        assert r["unit"], r["name"]
        assert r["goal"], r["name"]
        assert r["met"] in (True, False, None), r["name"]
        assert "error" not in r
    # the printed table has the columns and one line per row
    head = p.stdout.splitlines()[0].split()
    assert head[:3] == ["benchmark", "ours", "baseline"]
    assert {"ratio", "goal", "met"} <= set(head)
    for name in names:
        assert any(line.startswith(name + " ") for line in p.stdout.splitlines()), name


def test_a_benchmark_that_measured_nothing_is_one_line(monkeypatch, capsys, tmp_path):
    def nan_baseline(size):
        return [Row("nan_baseline", 1.0, math.nan, unit="s", goal="-", met=None)]

    def crashes(size):
        return [][0]  # an IndexError deep inside, as _percentiles([]) once was

    def good(size):
        return [Row.from_stats("good", Stat.of([2.0, 2.2, 1.8]), Stat.of([1.0, 1.0, 1.2]), unit="s", goal="-",
                               met=True)]

    fake = {"nothing": (lambda size: [], "no rows"), "nan": (nan_baseline, "NaN baseline"),
            "crash": (crashes, "raises"), "good": (good, "fine")}
    monkeypatch.setattr(suite, "BENCHMARKS", fake)
    out = tmp_path / "rows.json"
    rc = cli.main(["bench", "nothing", "nan", "crash", "good", "--json", str(out)])
    captured = capsys.readouterr()
    assert rc == 2
    assert "Traceback" not in captured.err
    errs = [line for line in captured.err.splitlines() if line.startswith("railwind bench: error:")]
    assert len(errs) == 3, captured.err
    assert any("nothing: nothing: measured nothing" in e for e in errs)
    assert any("nan: nan_baseline: baseline measured nothing" in e for e in errs)
    assert any("crash: IndexError" in e for e in errs)
    rows = json.loads(out.read_text())
    good_row = next(r for r in rows if r["name"] == "good")
    assert good_row["ours"] == 2.0
    assert good_row["ratio"] == pytest.approx(2.0)
    assert good_row["ours_spread"] == pytest.approx(0.2)
    assert good_row["repeats"] == 3
    assert {r["name"] for r in rows if "error" in r} == {"nothing", "nan", "crash"}


def test_unknown_benchmark_is_refused_in_one_line(capsys):
    assert cli.main(["bench", "no-such-bench"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "unknown benchmark" in err[0]
    assert "graph" in err[0]


def test_json_path_must_be_writable(capsys, tmp_path):
    assert cli.main(["bench", "wind", "--json", str(tmp_path / "missing" / "x.json")]) == 2
    assert "--json" in capsys.readouterr().err


def test_empty_latency_is_a_bench_error_not_an_index_error():
    from railwind_ros.bench.graph import _percentiles

    with pytest.raises(BenchError, match="delivered nothing"):
        _percentiles([], "railwind chain")
    p = _percentiles([0.001, 0.002, 0.003])
    assert p["median_us"] == pytest.approx(2000.0)
    assert p["n"] == 3


def test_stat_and_row_checks():
    s = Stat.of([3.0, 1.0, 2.0, math.nan])
    assert (s.median, s.spread, s.n) == (2.0, 1.0, 3)
    with pytest.raises(BenchError):
        Stat.of([math.nan], "x")
    with pytest.raises(BenchError, match="ratio"):
        Row("r", 1.0, 0.0, unit="s", goal="-", met=None).check()


def test_drop_counters_are_read_from_the_keys_the_nodes_publish():
    """The load and replay benches read the nodes' own counters; a renamed key is an error, never a 0
    (the 100-site load once reported all 180,000 offered readings as dropped: it read ``accepted``
    after the ingest node had renamed it ``accepted_count``)."""
    from types import SimpleNamespace

    from railwind_ros.bench.graph import _diag_rejected, _diag_total

    def st(name, values):  # a DiagnosticStatus as the bench sees it: values as strings
        return SimpleNamespace(values=[SimpleNamespace(key=k, value=str(v)) for k, v in values.items()])

    latest = {"railwind ingest: s000/a0": st("a", {"accepted_per_s": 10.0, "accepted_count": 600,
                                                    "rejected_rate_count": 2, "rejected_rate_per_s": 0.1,
                                                    "udp_datagrams_count": 7}),
              "railwind ingest: s000/a1": st("b", {"accepted_count": 598}),
              "railwind ingest: transport": st("c", {"lost_total": 0})}
    assert _diag_total(latest, "railwind ingest: s", "accepted_count") == 1198
    assert _diag_rejected(latest, "railwind ingest: s000/") == 2
    assert _diag_total(latest, "railwind ingest: transport", "lost_total") == 0
    with pytest.raises(BenchError, match="lack the counter 'accepted'"):
        _diag_total(latest, "railwind ingest: s", "accepted")
    with pytest.raises(BenchError, match="no diagnostics status"):
        _diag_total(latest, "railwind gust: readings", "received_count")
