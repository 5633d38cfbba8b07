"""Paired differences (SLAM loss minus baseline) with 95% t intervals, and the verdict they support.

Pairing: a `slam` record and a `baseline` record are a pair when they share table, dataset, run, metric
and seed. The trainer seeds the initial weights and the data order, so the two members of a pair differ
only in the SLAM loss. Within a (table, dataset, metric) group the pairs run over seeds and runs; the
interval is Student's t on the paired differences, mean +- t(0.975, n-1) * sd / sqrt(n). It needs at
least two pairs; with one the difference is shown without an interval.

Power: beside each interval stands the minimum detectable paired difference (MDE) of the design, the
smallest true mean difference that a two-sided paired t-test at 5% finds with 80% power given the number
of pairs and the observed standard deviation of the paired differences. It is exact for the t-test: the
noncentral t distribution (df n - 1, noncentrality delta sqrt(n) / sd), both rejection tails, solved for
delta; not the normal approximation (z_0.975 + z_0.8) sd / sqrt(n), which understates it at few pairs
(n = 3: 5.65 sd / sqrt(n) exact against 2.80; n = 10: 3.15). The verdict says when the paper's claimed effect
is smaller than the MDE: the design cannot detect an effect of the paper's size, so "not established"
there is no evidence against the paper. The paper's effect is read relatively, (slam - baseline) / |baseline|
applied to our baseline's mean, since our metrics live on another scale (a synthetic benchmark, smaller models);
its absolute difference is shown beside it.

Practical size: an interval can exclude zero for a difference far below anything the paper claims (three
seeds of nearly identical runs give a narrow interval), and such a difference moves with the last bits of the
data, e.g. from one CPU to another. So a claim "holds" (or is "contradicted") only when its interval excludes
zero and the measured difference is at least PRACTICAL_FRACTION of the paper's relative effect at our scale;
otherwise it is "not established (effect below practical size)". Where the paper gives no effect to size it
against, the interval alone decides.
"""

from __future__ import annotations

import math

import pandas as pd
from scipy import integrate, optimize, stats

from diffslam.results.tables import paper_value

# Whether a smaller value of a metric is better. Metrics absent here (e.g. frame counts) get no verdict.
LOWER_IS_BETTER = {"mse": True, "chamfer": True, "chamfer_dynamic": True, "chamfer_static": True, "ate": True,
                   "rpe_trans": True, "rpe_rot": True, "kiss_ate": True, "kiss_rpe_trans": True, "kiss_rpe_rot": True,
                   "miou": False, "precision": False, "recall": False}
METRIC_LABELS = {"mse": "MSE", "chamfer": "Chamfer distance", "chamfer_dynamic": "Chamfer, dynamic region",
                 "chamfer_static": "Chamfer, static region", "ate": "ATE", "rpe_trans": "RPE (translation)",
                 "rpe_rot": "RPE (rotation)", "kiss_ate": "KISS-ICP ATE",
                 "kiss_rpe_trans": "KISS-ICP RPE (translation)", "kiss_rpe_rot": "KISS-ICP RPE (rotation)",
                 "miou": "mIoU", "precision": "precision", "recall": "recall",
                 "frames": "frames"}
PRACTICAL_FRACTION = 0.10
"""The smallest |slam - baseline|, as a share of |the paper's relative effect at our scale|, that counts."""
BELOW_PRACTICAL = "not established (effect below practical size)"
OUTCOMES = ("holds", "contradicted", "not established", BELOW_PRACTICAL, "untestable")
"""Every outcome of a comparison; a table's verdict may instead be "uninformative" (`informative`)."""
PAIR_KEY = ["table", "dataset", "run", "metric", "seed"]
GROUP_KEY = ["table", "dataset", "metric"]


def power_of_paired_t(delta: float, sd: float, n: int, alpha: float = 0.05) -> float:
    """Power of the two-sided paired t-test at level `alpha` with `n` pairs whose differences have standard
    deviation `sd`, when the true mean difference is `delta`: P(|T| > t_crit) for T noncentral t (df n - 1,
    noncentrality delta sqrt(n) / sd), from scipy's `nct`; where that returns NaN (df = 1 and a large nc)
    T = (Z + nc) / sqrt(V / df) is integrated numerically over the chi-square V instead."""
    df = n - 1
    crit = float(stats.t.ppf(1 - alpha / 2, df))
    nc = delta * math.sqrt(n) / sd
    power = float(stats.nct.sf(crit, df, nc) + stats.nct.cdf(-crit, df, nc))
    if math.isfinite(power):
        return power

    def rejecting(v: float) -> float:
        scaled = crit * math.sqrt(v / df)
        return float(stats.chi2.pdf(v, df) * (stats.norm.sf(scaled - nc) + stats.norm.cdf(-scaled - nc)))

    return float(integrate.quad(rejecting, 0.0, math.inf, limit=200)[0])


def minimum_detectable_difference(sd: float, n: int, power: float = 0.8, alpha: float = 0.05) -> float:
    """The smallest |mean paired difference| a two-sided paired t-test at `alpha` detects with `power`,
    for `n` pairs with standard deviation `sd` of the differences (exact, noncentral t). NaN below two
    pairs or for a non-finite sd; 0 for sd 0."""
    if n < 2 or not math.isfinite(sd):
        return math.nan
    if sd == 0:
        return 0.0
    # the exact MDE is above the normal approximation; bracketing from it keeps the noncentrality small
    # (scipy's nct is unreliable at large noncentrality and many degrees of freedom)
    normal = (stats.norm.ppf(1 - alpha / 2) + stats.norm.ppf(power)) * sd / math.sqrt(n)
    upper = 2 * normal
    while power_of_paired_t(upper, sd, n, alpha) < power:
        upper *= 2
    return float(optimize.brentq(lambda d: power_of_paired_t(d, sd, n, alpha) - power, normal, upper, xtol=1e-12 * sd))


def paired_differences(records: pd.DataFrame, confidence: float = 0.95) -> pd.DataFrame:
    """Per (table, dataset, metric): mean of slam - baseline over the paired (run, seed) records, with its CI.

    Columns: table, dataset, metric, n_pairs, runs (the runs paired over, comma-separated), mean_diff, ci_low,
    ci_high (NaN below two pairs), sd_diff (standard deviation of the paired differences), mde (the minimum
    detectable difference at n_pairs, 80% power, 5% two-sided, from sd_diff), paper_diff (the paper's
    slam - baseline, averaged over the same runs; NaN where the paper has none), paper_relative (the paper's
    (slam - baseline) / |baseline| over the same runs), paper_at_our_scale (paper_relative times the mean of our
    paired baseline values: the paper's effect on our metric's scale), detectable (whether |paper_at_our_scale|
    >= mde: our benchmark and models are not the paper's, so its relative change is what carries over),
    detectable_absolute (whether |paper_diff| >= mde), each None where a term is NaN, lower_is_better (None for
    metrics without a direction), effect_share (mean_diff / paper_at_our_scale: 1 is the paper's effect, negative
    the opposite direction; NaN without a paper effect), outcome (`claim_outcome`).
    """
    slam = records[records["variant"] == "slam"].set_index(PAIR_KEY)["value"]
    base = records[records["variant"] == "baseline"].set_index(PAIR_KEY)["value"]
    diffs = pd.concat([(slam - base).rename("diff"), base.rename("base")], axis=1).dropna().reset_index()
    rows = []
    for (table, dataset, metric), group in diffs.groupby(GROUP_KEY, sort=False):
        d = group["diff"].to_numpy(dtype=float)
        n = len(d)
        mean = float(d.mean())
        low = high = sd = math.nan
        if n >= 2:
            sd = float(d.std(ddof=1))
            sem = sd / math.sqrt(n)
            half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sem
            low, high = mean - half, mean + half
        runs = sorted(group["run"].astype(str).unique())
        lower = LOWER_IS_BETTER.get(metric)
        mde = minimum_detectable_difference(sd, n)
        paper, relative = _paper_diff(table, dataset, metric, runs)
        at_our_scale = relative * float(group["base"].mean())
        share = mean / at_our_scale if math.isfinite(at_our_scale) and at_our_scale != 0 else math.nan
        rows.append({"table": table, "dataset": dataset, "metric": metric, "n_pairs": n, "runs": ",".join(runs),
                     "mean_diff": mean, "ci_low": low, "ci_high": high, "sd_diff": sd, "mde": mde,
                     "paper_diff": paper, "paper_relative": relative, "paper_at_our_scale": at_our_scale,
                     "detectable": _at_least(at_our_scale, mde), "detectable_absolute": _at_least(paper, mde),
                     "lower_is_better": lower, "effect_share": share,
                     "outcome": claim_outcome(low, high, lower, share)})
    columns = ["table", "dataset", "metric", "n_pairs", "runs", "mean_diff", "ci_low", "ci_high", "sd_diff", "mde",
               "paper_diff", "paper_relative", "paper_at_our_scale", "detectable", "detectable_absolute",
               "lower_is_better", "effect_share", "outcome"]
    return pd.DataFrame(rows, columns=columns)


def _paper_diff(table: str, dataset: str, metric: str, runs: list[str]) -> tuple[float, float]:
    """The paper's slam - baseline and its relative change (slam - baseline) / |baseline|, each averaged over
    `runs` (NaN where the paper has no pair; the relative change also where its baseline is 0)."""
    diffs, relative = [], []
    for run in runs:
        s, b = (paper_value(table, dataset, run, metric, v) for v in ("slam", "baseline"))
        if s is not None and b is not None:
            diffs.append(s - b)
            if b != 0:
                relative.append((s - b) / abs(b))
    return (sum(diffs) / len(diffs) if diffs else math.nan,
            sum(relative) / len(relative) if relative else math.nan)


def _at_least(effect: float, mde: float) -> bool | None:
    """|effect| >= mde, None where either is NaN."""
    return None if math.isnan(mde) or math.isnan(effect) else bool(abs(effect) >= mde)


def claim_outcome(ci_low: float, ci_high: float, lower_is_better: bool | None,
                  effect_share: float = math.nan) -> str:
    """Whether "the SLAM loss improves the metric" holds given the CI of slam - baseline and the measured
    difference's share of the paper's relative effect at our scale (`effect_share`, NaN: no paper effect).

    "holds": the whole interval lies on the improving side of zero; "contradicted": on the worsening side;
    either only when |effect_share| >= PRACTICAL_FRACTION (or there is no paper effect), else BELOW_PRACTICAL;
    "not established": the interval contains zero; "untestable": no interval (fewer than two pairs) or a
    metric without a better direction.
    """
    if lower_is_better is None or math.isnan(ci_low) or math.isnan(ci_high):
        return "untestable"
    improving_low, improving_high = (ci_low, ci_high) if lower_is_better else (-ci_high, -ci_low)
    if improving_low <= 0 <= improving_high:
        return "not established"
    if math.isfinite(effect_share) and abs(effect_share) < PRACTICAL_FRACTION:
        return BELOW_PRACTICAL
    return "holds" if improving_high < 0 else "contradicted"


def short_verdict(row: pd.Series) -> str:
    """A comparison's outcome, with the measured share of the paper's effect where the interval excludes zero,
    e.g. "holds: 45 % of the paper's effect", "not established (effect below practical size): 0.5 % of the
    paper's effect". The summary table shows it; the long verdict's clause starts with it."""
    outcome = row["outcome"]
    share = row.get("effect_share", math.nan)
    if outcome not in ("holds", "contradicted", BELOW_PRACTICAL):
        return outcome
    if share is None or not math.isfinite(share):
        return f"{outcome} (the paper reports no effect to size it against)"
    return f"{outcome}: {_percent(100 * share)} % of the paper's effect"


def _percent(value: float) -> str:
    """Three significant digits without an exponent (317, 45.3, 0.5, 0.034)."""
    return f"{value:.0f}" if abs(value) >= 100 else f"{value:.3g}"


def _clause(row: pd.Series) -> str:
    """One comparison in one sentence: the short verdict, then its numbers."""
    label = METRIC_LABELS.get(row["metric"], row["metric"])
    n = int(row["n_pairs"])
    if row["outcome"] == "untestable":
        return f"{label} on {row['dataset']}: untestable (slam - baseline {row['mean_diff']:.4g} from {n} pair)."
    numbers = f"slam - baseline {row['mean_diff']:.4g}, 95% CI [{row['ci_low']:.4g}, {row['ci_high']:.4g}], {n} pairs"
    return f"{label} on {row['dataset']}: {short_verdict(row)} ({numbers}{_power_note(row)})."


def _power_note(row: pd.Series) -> str:
    """The design's minimum detectable difference (MDE) beside the paper's effect at our scale."""
    mde, paper = row.get("mde", math.nan), row.get("paper_diff", math.nan)
    if mde is None or math.isnan(mde):
        return ""
    note = f"; MDE {mde:.3g}"
    if paper is None or math.isnan(paper):
        return note + "; the paper reports no difference"
    relative, scaled = row.get("paper_relative", math.nan), row.get("paper_at_our_scale", math.nan)
    if relative is None or math.isnan(relative) or scaled is None or math.isnan(scaled):
        return note + f"; the paper's difference {paper:.3g} is {'' if abs(paper) >= mde else 'not '}detectable"
    detectable = "detectable" if abs(scaled) >= mde else "not detectable by this design"
    return note + f"; the paper's {100 * relative:+.1f} % is {scaled:.3g} at our scale, {detectable}"


def verdict(differences: pd.DataFrame, table: str, uninformative: str | None = None) -> str:
    """A short paragraph, computed from `paired_differences` rows of `table`: one sentence per compared metric,
    each starting with its outcome (`short_verdict`); or, when the baseline has not learned the task,
    `uninformative` (from `diffslam.reports.informative.uninformative_reason`, starting "uninformative: ")."""
    if uninformative is not None:
        return f"{uninformative}; the SLAM loss's effect is not judged."
    rows = differences[(differences["table"] == table) & differences["lower_is_better"].notna()]
    if rows.empty:
        return "untestable: no paired slam/baseline results."
    return " ".join(_clause(r) for _, r in rows.iterrows())
