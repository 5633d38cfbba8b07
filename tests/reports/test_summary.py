"""The summary table says what the full verdicts say: built from records where every verdict occurs (holds,
contradicted, not established, not established below practical size, uninformative, untestable), each summary
row's verdict is the first words of its table's full verdict, coloured as the legend says."""

import json
import re

import pandas as pd

from diffslam.reports.paired import BELOW_PRACTICAL, METRIC_LABELS
from diffslam.reports.summary import LEGEND, OUTCOME_COLOURS, cpu_line, outcome_of, report_summary, summary_rows
from diffslam.results.records import write_records

COLS = ["table", "dataset", "run", "metric", "variant", "seed", "value"]
SPREAD = (-0.01, 0.0, 0.01)


def _pairs(table, dataset, run, metric, baseline, slam, seeds=3, references=None):
    rows = [(table, dataset, run, metric, "baseline", s, baseline + SPREAD[s]) for s in range(seeds)]
    rows += [(table, dataset, run, metric, "slam", s, slam[s] if isinstance(slam, tuple) else slam + SPREAD[s])
             for s in range(seeds)]
    rows += [(table, dataset, run, metric, name, 0, value) for name, value in (references or {}).items()]
    return rows


def _every_verdict() -> pd.DataFrame:
    rows = []
    # the paper: -5.3 % of the MSE; here -0.02 on 0.10, a CI far from zero: holds, at 380 % of the paper's
    rows += _pairs("table1", "semantickitti", "test", "mse", 0.10, 0.08,
                   references={"constant_elevation": 0.3, "ransac_plane": 0.2})
    # a worse Chamfer by 0.5, the paper's -11 % is -0.34 here: contradicted
    rows += _pairs("table2", "carla64", "avg_9_14", "chamfer", 3.0, 3.5,
                   references={"copy_input": 10.0, "mean_scan": 12.0})
    rows += _pairs("table2", "ard16", "3", "chamfer", 0.2, 0.19, seeds=1,  # one pair: untestable
                   references={"copy_input": 1.0, "mean_scan": 1.2})
    # an interval that excludes zero for 0.5 % of the paper's -6.6 %: below practical size
    rows += _pairs("table4", "carla64", "avg_9_14", "chamfer", 9.0,
                   tuple(9.0 + spread - shift for spread, shift in zip(SPREAD, (0.0029, 0.003, 0.0031), strict=True)),
                   references={"mean_scan": 20.0, "pooled_code": 15.0})
    # slam values on both sides of the baseline: not established
    rows += _pairs("tableA2", "carla64", "09", "chamfer", 2.0, (1.8, 2.2, 2.0),
                   references={"mean_scan": 10.0, "pooled_code": 8.0})
    # the copy of the input beats the baseline: uninformative, whatever the slam - baseline difference
    rows += _pairs("tableA1", "carla64", "09", "chamfer", 2.0, 1.5, references={"copy_input": 0.5, "mean_scan": 9.0})
    return pd.DataFrame(rows, columns=COLS)


def _write(tmp_path, records):
    paths = []
    for table, group in records.groupby("table", sort=False):
        paths.append(write_records(group, tmp_path / f"{table}.csv"))
    return paths


def test_the_summary_says_what_the_full_verdicts_say_for_every_verdict(tmp_path):
    records = _every_verdict()
    rows = summary_rows(records, primary_only=True)
    html, verdicts = report_summary(_write(tmp_path, records), primary_only=True)
    outcomes = [outcome_of(v) for v in rows["verdict"]]
    assert set(outcomes) == {"holds", "contradicted", "not established", BELOW_PRACTICAL, "uninformative",
                             "untestable"}
    for row in rows.itertuples():
        full = verdicts[row.table]
        if row.verdict == "uninformative":
            assert full.startswith("uninformative: the baseline does not beat copy_input on Chamfer distance")
        else:
            metric = "MSE" if row.table == "table1" else METRIC_LABELS["chamfer"]
            dataset = row.claim.rsplit("(", 1)[1].rstrip(")")
            assert f"{metric} on {dataset}: {row.verdict} (" in full, (row.verdict, full)
    by_claim = dict(zip(rows["table"] + " " + rows["claim"], rows["verdict"], strict=True))
    assert by_claim["table1 SLAM loss lowers MSE (semantickitti)"] == "holds: 380 % of the paper's effect"
    assert by_claim["table2 SLAM loss lowers Chamfer distance (carla64)"].startswith("contradicted: -")
    assert by_claim["table4 SLAM loss lowers Chamfer distance (carla64)"].startswith(
        "not established (effect below practical size): 0.")
    # each row coloured as its verdict, grey for uninformative and untestable
    colours = re.findall(r"<tr style='background:(#[0-9a-f]{6})'>", html)
    assert colours == [OUTCOME_COLOURS[o] for o in outcomes]
    grey = OUTCOME_COLOURS["untestable"]
    assert OUTCOME_COLOURS["uninformative"] == grey and "grey: uninformative" in LEGEND
    assert [c == grey for c in colours] == [o in ("uninformative", "untestable") for o in outcomes]


def test_the_summary_states_the_cpu_level_the_benchmark_was_made_at(tmp_path):
    stats = tmp_path / "dataset.json"
    figures = {"cpu_isa": "avx2", "threads": 1, "numpy_simd": "X86_V3", "openblas_core": "Haswell"}
    stats.write_text(json.dumps({"carla64": {"summary": {"frames": 3, **figures}, "sequences": {}}}))
    assert cpu_line(stats).startswith("Made under the CPU pin at avx2 (numpy X86_V3, OpenBLAS Haswell, 1 thread(s))")
    stats.write_text(json.dumps({"carla64": {"summary": {**figures, "cpu_isa": "native", "numpy_simd": "AVX512_ICL"},
                                             "sequences": {}}}))
    assert cpu_line(stats).startswith("Made without the CPU pin (runtime.cpu_isa: native; numpy AVX512_ICL")
    assert cpu_line(tmp_path / "missing.json") == "" and cpu_line(None) == ""
    html, _ = report_summary(_write(tmp_path, _every_verdict()), stats_path=stats)
    assert "Made without the CPU pin" in html


def test_the_readme_results_open_with_the_cpu_level(tmp_path):
    from diffslam.reports.readme import results_markdown

    stats = tmp_path / "dataset.json"
    stats.write_text(json.dumps({"kitti": {"summary": {"cpu_isa": "avx2", "threads": 1, "numpy_simd": "X86_V3",
                                                       "openblas_core": "Haswell"}, "sequences": {}}}))
    text = results_markdown(tmp_path / "tables", tmp_path / "records", tmp_path / "trajectories", stats)
    assert text.startswith("Made under the CPU pin at avx2 (numpy X86_V3, OpenBLAS Haswell, 1 thread(s)): an x86-64")
    assert not results_markdown(tmp_path / "tables", tmp_path / "records", tmp_path, tmp_path / "none").startswith(
        "Made")
