"""The summary of a model-mismatch Monte Carlo (``summary.md``): what was sampled, the
failure probability (against the path tolerance, all parameters spread and one at a time),
the distribution of each metric, the Sobol' indices (the unresolved ones flagged), their
convergence with the base sample, and statements computed from the numbers."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from ttwr_mj.output.tables import markdown_table
from ttwr_mj.studies.mismatch.plots import TORNADO_OUTPUTS
from ttwr_mj.studies.mismatch.stats import (
    MATTERS,
    RESOLVED_RANGE,
    RESOLVED_WIDTH,
    TRACKING_TOLERANCE,
)

#: How summary.md marks an unresolved index.
UNRESOLVED = "(unresolved)"


def _g(x: float | None, digits: int = 3) -> str:
    return "-" if x is None else f"{x:.{digits}g}"


def _ci(ci: list[float] | None) -> str:
    return "-" if ci is None else f"[{_g(ci[0])}, {_g(ci[1])}]"


def _index(entry: Mapping[str, Any], key: str) -> str:
    """An index with its interval, marked :data:`UNRESOLVED` where it is."""
    if entry[key] is None:
        return "-"
    flag = f" {UNRESOLVED}" if entry[f"{key}_resolved"] is False else ""
    return f"{entry[key]:.2f} {_ci([round(v, 2) for v in entry[f'{key}_ci']])}{flag}"


def _share(fp: Mapping[str, Any]) -> str:
    return f"{fp['value']:.3g} {_ci(fp['ci'])}"


def failure_table(summary: Mapping[str, Any]) -> str:
    """The failure probability [95 % Wilson interval] at each path tolerance: every parameter
    spread, and each one-at-a-time parameter alone."""
    curves = {"all spread": summary["failure_curve"]}
    curves.update({f"{p} alone": e["failure_curve"]
                   for p, e in (summary["one_at_a_time"] or {}).items()})
    rows = [[f"{tol:g}", *(f"{c['value'][k]:.3g} {_ci(c['ci'][k])}" for c in curves.values())]
            for k, tol in enumerate(summary["failure_curve"]["tolerance_m"])]
    return markdown_table(["tolerance [m]", *(f"{name} ({c['cases']} runs)"
                                              for name, c in curves.items())], rows)


def oat_table(summary: Mapping[str, Any]) -> str:
    """Each one-at-a-time parameter's failure probability beside every parameter spread."""
    fp = summary["failure_probability"]
    rows = [["all spread", f"{fp['failed']} / {fp['cases']}", _share(fp),
             ", ".join(f"{k}: {v}" for k, v in summary["statuses"].items())]]
    for name, entry in summary["one_at_a_time"].items():
        one = entry["failure_probability"]
        rows.append([f"{name} alone", f"{one['failed']} / {one['cases']}", _share(one),
                     ", ".join(f"{k}: {v}" for k, v in entry["statuses"].items())])
    return markdown_table(["spread", "failed", "failure probability [95 % CI]", "statuses"],
                          rows)


def convergence_tables(summary: Mapping[str, Any]) -> list[str]:
    """The unresolved indices at each base sample, and the total index of each tornado
    output that varies, per parameter, against the base sample."""
    conv = summary["index_convergence"]
    d = len(summary["parameters"])
    out = [markdown_table(["N", "runs", "unresolved / reported indices"],
                          [[r["n"], r["n"] * (d + 2) + 1, f"{r['unresolved']} / {r['reported']}"]
                           for r in conv["by_rung"]])]
    sens = summary["sensitivity"]
    for output in (o for o in TORNADO_OUTPUTS if o in sens["outputs"]):
        if all(e[output]["total_order"] is None for e in sens["indices"].values()):
            continue
        rows = [[p, *(_index(r["indices"][p][output], "total_order") for r in conv["by_rung"])]
                for p in sens["indices"]]
        out += [f"Total index of `{output}` against N:", "",
                markdown_table(["parameter", *(f"N = {n}" for n in conv["rungs"])], rows)]
    return out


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
    curve = summary["failure_curve"]
    out = [f"- {fp['failed']} of {fp['cases']} runs did not finish physically (statuses "
           + ", ".join(f"{k}: {v}" for k, v in summary["statuses"].items())
           + f"): failure probability {fp['value']:.3g} {_ci(fp['ci'])} (Wilson), at the path "
           f"tolerance {curve['default_tolerance_m']:g} m; from {curve['value'][0]:.3g} at "
           f"{curve['tolerance_m'][0]:g} m to {curve['value'][-1]:.3g} "
           f"{_ci(curve['ci'][-1])} at {curve['tolerance_m'][-1]:g} m."]
    for name, entry in (summary["one_at_a_time"] or {}).items():
        one = entry["failure_probability"]
        out.append(f"- {name} spread alone (the rest nominal): {one['failed']} of "
                   f"{one['cases']} runs fail, {_share(one)}.")
    for name, m in summary["metrics"].items():
        if m["nominal"] and m["q95"] is not None and name.endswith("_m"):
            out.append(f"- {name}: nominal {_g(m['nominal'])}, median {_g(m['q50'])} "
                       f"{_ci(m['q50_ci'])}, 95 % of the finished runs below {_g(m['q95'])} "
                       f"{_ci(m['q95_ci'])} ({m['q95'] / m['nominal']:.3g} x nominal).")
    verdicts = summary["verdicts"]
    if verdicts is None:
        return out
    sensitivity = summary["sensitivity"]
    sens = sensitivity["indices"]
    out.append(f"- {sensitivity['unresolved']} of the {sensitivity['reported']} reported "
               f"indices are unresolved at N = {summary['cases']} (interval wider than "
               f"{RESOLVED_WIDTH:g} or estimate outside [{RESOLVED_RANGE[0]:g}, "
               f"{RESOLVED_RANGE[1]:g}]): they rank nothing and drive no verdict.")
    loose = [p for p, v in verdicts.items() if "failed" in v["unresolved"]]
    if loose:
        out.append("- Unresolved total indices of failed: " + "; ".join(
            f"{p} {_index(sens[p]['failed'], 'total_order')}" for p in loose) + ".")
    for kind, text in (("breaks", "make runs fail"),
                       ("degrades", f"spread the cross-track errors by more than "
                                    f"{TRACKING_TOLERANCE * 100:g} cm")):
        names = [p for p, v in verdicts.items() if v["verdict"] == kind]
        if names:
            output = "failed" if kind == "breaks" else None
            out.append(f"- Errors that {text}: " + "; ".join(
                f"{p} ({_driver(sens[p], output or _widest(summary, v['drives']))})"
                for p, v in ((p, verdicts[p]) for p in names)) + ".")
    for kind, text in (("unresolved", "Unresolved (an index that could make it break or "
                                      "degrade is unresolved: the runs cannot tell at this N)"),
                       ("tolerated", "Tolerated")):
        names = [p for p, v in verdicts.items() if v["verdict"] == kind]
        if names:
            out.append(f"- {text}: " + ", ".join(names) + ".")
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
    lines += ["## Failures against the path tolerance", "",
              "A run is `lost` when its tractor gets farther from the path than the path "
              f"tolerance ({summary['failure_curve']['default_tolerance_m']:g} m for the "
              "statuses). The same runs judged at other tolerances, from their recorded peak "
              "offsets (no run made again); failure probability [95 % Wilson interval]:", "",
              failure_table(summary)]
    ref = summary.get("reference")
    if ref is not None:
        fp, other = ref["failure_probability"], ref["failure_probability_reference"]
        lines += ["## Against the same cases on other settings", "",
                  f"`{ref['folder']}` ({ref['method']}): {ref['runs']} runs; the same status "
                  f"in {ref['status_agree']} ({ref['status_agree_share']:.2f} "
                  f"[{ref['status_agree_ci'][0]:.2f}, {ref['status_agree_ci'][1]:.2f}]), "
                  f"failed or not alike in {ref['failed_agree']}; failed here only "
                  f"{ref['failed_here_only']}, there only {ref['failed_there_only']}; failure "
                  f"probability {fp['value']:.2f} [{fp['ci'][0]:.2f}, {fp['ci'][1]:.2f}] "
                  f"here, {other['value']:.2f} [{other['ci'][0]:.2f}, {other['ci'][1]:.2f}] "
                  "there.", ""]
    if summary["one_at_a_time"] is not None:
        lines += ["## One parameter at a time", "",
                  f"{summary['cases']} runs per parameter with that parameter drawn as in the "
                  "Monte Carlo cases and every other one nominal, beside all of them spread "
                  f"(at the tolerance {summary['failure_curve']['default_tolerance_m']:g} m):",
                  "", oat_table(summary)]
    if summary["sensitivity"] is not None:
        lines += ["## Sensitivity", "", summary["sensitivity"]["method"] + ". An index is "
                  f"*unresolved*, marked {UNRESOLVED}, when its interval is wider than "
                  f"{RESOLVED_WIDTH:g} or its estimate lies outside "
                  f"[{RESOLVED_RANGE[0]:g}, {RESOLVED_RANGE[1]:g}]: it ranks nothing. Verdict: "
                  f"a parameter *drives* an output when its total index is resolved and above "
                  f"{MATTERS:g} with 95 % confidence; it *breaks* the controller when it drives "
                  "`failed`, *degrades* it when it drives a cross-track error whose q95 - q05 "
                  f"exceeds {TRACKING_TOLERANCE * 100:g} cm, else its spread is *tolerated*, "
                  "or *unresolved* when its index of `failed` or of such an error is.",
                  "", "First-order indices [95 % CI]:", "",
                  sensitivity_table(summary, "first_order"),
                  "Total indices [95 % CI]:", "", sensitivity_table(summary, "total_order")]
    if summary["index_convergence"] is not None:
        conv = summary["index_convergence"]
        since = conv["resolved_from"]
        lines += ["## Index convergence", "",
                  "The indices from the first N rows of the same nested design (no more runs); "
                  + (f"every reported index is resolved from N = {since} on." if since is not None
                     else "some index is unresolved at every N of the ladder."), "",
                  *convergence_tables(summary)]
    lines += ["## Reading the numbers", "", *observations(summary), "", "## Figures", "",
              "- `histograms.png`: each metric over the finished cases, the nominal run in red",
              "- `failure.png`: the failure probability against the path tolerance, Wilson "
              "bands"]
    if summary["sensitivity"] is not None:
        lines.append("- `tornado.png`: total and first-order indices by parameter (the "
                     "unresolved ones apart, hatched)")
    if summary["index_convergence"] is not None:
        lines.append("- `convergence.png`: the total indices against the base sample N")
    lines.append("")
    return "\n".join(lines)
