"""The summary of a model-mismatch Monte Carlo (``summary.md``): what was sampled, the
failure probability, the distribution of each metric, the Sobol' indices and statements
computed from the numbers."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ttwr_mj.output.tables import markdown_table
from ttwr_mj.studies.mismatch.stats import MATTERS, TRACKING_TOLERANCE


def _g(x: float | None, digits: int = 3) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def _ci(ci: list[float] | None) -> str:
    return "-" if ci is None else f"[{_g(ci[0])}, {_g(ci[1])}]"


def _index(entry: Mapping[str, Any], key: str) -> str:
    if entry[key] is None:
        return "-"
    return f"{entry[key]:.2f} {_ci([round(v, 2) for v in entry[f'{key}_ci']])}"


def spread_table(summary: Mapping[str, Any]) -> str:
    """The sampled parameters: nominal value and interval."""
    rows = [[name, p["nominal"], p["low"], p["high"], p["unit"]]
            for name, p in summary["parameters"].items()]
    return markdown_table(["parameter", "nominal", "low", "high", "unit"], rows)


def metric_table(summary: Mapping[str, Any]) -> str:
    """Each metric: nominal run, mean, quantiles and their intervals."""
    rows = []
    for name, m in summary["metrics"].items():
        rows.append([name, _g(m["nominal"]), f"{_g(m['mean'])} {_ci(m['mean_ci'])}",
                     _g(m["q05"]), f"{_g(m['q50'])} {_ci(m['q50_ci'])}",
                     f"{_g(m['q95'])} {_ci(m['q95_ci'])}", f"{m['n']} / {summary['cases']}"])
    return markdown_table(["metric", "nominal", "mean [95 % CI]", "q05", "q50 [95 % CI]",
                           "q95 [95 % CI]", "finished"], rows)


def sensitivity_table(summary: Mapping[str, Any], key: str) -> str:
    """The Sobol' index ``key`` (first_order or total_order) of each parameter for each
    output, with its interval."""
    sens = summary["sensitivity"]
    rows = [[param, summary["verdicts"][param]["verdict"],
             *(_index(by_output[o], key) for o in sens["outputs"])]
            for param, by_output in sens["indices"].items()]
    return markdown_table(["parameter", "verdict", *sens["outputs"]], rows)


def observations(summary: Mapping[str, Any]) -> list[str]:
    """Statements the numbers support, computed from them."""
    fp = summary["failure_probability"]
    out = [f"- {fp['failed']} of {fp['cases']} runs did not finish physically (statuses "
           + ", ".join(f"{k}: {v}" for k, v in summary["statuses"].items())
           + f"): failure probability {fp['value']:.3g} {_ci(fp['ci'])} (Wilson)."]
    for name, m in summary["metrics"].items():
        if m["nominal"] and m["q95"] is not None and name.endswith("_m"):
            out.append(f"- {name}: nominal {_g(m['nominal'])}, median {_g(m['q50'])} "
                       f"{_ci(m['q50_ci'])}, 95 % of the finished runs below {_g(m['q95'])} "
                       f"{_ci(m['q95_ci'])} ({m['q95'] / m['nominal']:.3g} x nominal).")
    verdicts = summary["verdicts"]
    if verdicts is None:
        return out
    sens = summary["sensitivity"]["indices"]
    for kind, text in (("breaks", "make runs fail"),
                       ("degrades", f"spread the cross-track errors by more than "
                                    f"{TRACKING_TOLERANCE * 100:g} cm")):
        names = [p for p, v in verdicts.items() if v["verdict"] == kind]
        if names:
            output = "failed" if kind == "breaks" else None
            out.append(f"- Errors that {text}: " + "; ".join(
                f"{p} ({_driver(sens[p], output or _widest(summary, v['drives']))})"
                for p, v in ((p, verdicts[p]) for p in names)) + ".")
    tolerated = [p for p, v in verdicts.items() if v["verdict"] == "tolerated"]
    if tolerated:
        out.append("- Tolerated: " + ", ".join(tolerated) + ".")
    for name, m in summary["metrics"].items():
        drivers = sorted((p for p, v in verdicts.items() if name in v["drives"]),
                         key=lambda p: -sens[p][name]["total_order"])
        if drivers:
            out.append(f"- The spread of {name} (q05 {_g(m['q05'])}, q95 {_g(m['q95'])}) "
                       "comes from " + ", ".join(
                           f"{p} ({_index(sens[p][name], 'total_order')})" for p in drivers)
                       + ".")
    return out


def _driver(indices: Mapping[str, Any], output: str) -> str:
    return f"total index of {output} {_index(indices[output], 'total_order')}"


def _widest(summary: Mapping[str, Any], outputs: list[str]) -> str:
    """The cross-track error with the widest spread among ``outputs``."""
    tracks = [o for o in outputs if "cross_track" in o]
    return max(tracks, key=lambda o: summary["metrics"][o]["q95"] - summary["metrics"][o]["q05"])


def summary_markdown(summary: Mapping[str, Any], command: str) -> str:
    """The Monte Carlo's summary page."""
    versions = summary["versions"]
    lines = [
        f"# Model mismatch: {summary['scenario']} on {summary['engine']}",
        "",
        f"Produced by `{command}` (ttwr_mj {versions.get('ttwr_mj', '?')}, MuJoCo "
        f"{versions.get('mujoco', '?')}); {summary['cases']} Monte Carlo cases, seed "
        f"{summary['seed']}, spread scale {summary['spread_scale']:g}, {summary['runs']} runs "
        "in all. The plant's parameters are drawn from the intervals below (a scrambled "
        "Sobol' sequence); the controller keeps the nominal model. All numbers: "
        "`summary.json`, `cases.csv`; per-run files: `cases/` (not committed).",
        "",
        "## Sampled parameters",
        "",
        spread_table(summary),
        "## Failures",
        "",
        f"A run fails when it does not finish in a physical regime (finished: status "
        f"{', '.join(summary['finished_statuses'])}); the nominal robot's run: "
        f"{summary['nominal']['status']}.",
        "",
        "## Metrics (over the runs that finished)",
        "",
        metric_table(summary),
    ]
    if summary["sensitivity"] is not None:
        lines += ["## Sensitivity", "", summary["sensitivity"]["method"] + ". Verdict: a "
                  f"parameter *drives* an output when its total index is above {MATTERS:g} "
                  "with 95 % confidence; it *breaks* the controller when it drives `failed`, "
                  "*degrades* it when it drives a cross-track error whose q95 - q05 exceeds "
                  f"{TRACKING_TOLERANCE * 100:g} cm, else its spread is *tolerated*.", "",
                  "First-order indices [95 % CI]:", "", sensitivity_table(summary, "first_order"),
                  "Total indices [95 % CI]:", "", sensitivity_table(summary, "total_order")]
    lines += ["## Reading the numbers", "", *observations(summary), "", "## Figures", "",
              "- `histograms.png`: each metric over the finished cases, the nominal run in red"]
    if summary["sensitivity"] is not None:
        lines.append("- `tornado.png`: total and first-order indices by parameter")
    lines.append("")
    return "\n".join(lines)
