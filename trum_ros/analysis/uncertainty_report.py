"""The markdown summary of an uncertainty study (:mod:`trum_ros.analysis.uncertainty`)."""

from __future__ import annotations

import math
from collections.abc import Mapping

from trum_ros.analysis.uncertainty import OUTPUTS, STARTS, THESIS_REFERENCES

#: Parameters listed per output in the sensitivity table.
TOP_PARAMETERS = 3


def _g(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{value:.3g}"


def _band(stats: Mapping[str, float]) -> str:
    text = "– (no value)" if stats["n"] == 0 else f"{_g(stats['median'])} [{_g(stats['p05'])}, {_g(stats['p95'])}]"
    return text + f"; default {_g(stats['default'])}"


def _references(name: str) -> str:
    refs = THESIS_REFERENCES.get(name, ())
    return "; ".join(f"{label}: {_g(lo)}" + (f"–{_g(hi)}" if hi > lo else "") for label, lo, hi in refs) or "–"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(r) + " |" for r in rows]


def summary_markdown(result: Mapping, command: str) -> str:
    """The study's settings, its parameters, the bands beside the thesis and the
    sensitivities, as markdown."""
    cases = result["cases"]
    runs = len(result["rows"])
    lines = ["# Uncertainty study", "", f"`{command}`", "",
             f"{result['samples']} samples ({result['design']}, seed {result['seed']}) × {len(cases)} cases × "
             f"{len(STARTS)} starts = {runs} runs of the {result['model']} model, and one per case and start at "
             f"the case's own values; {result['failed']} stopped early "
             f"(their values are left out). Warm start at {result['warm_spin_rad_s']:g} rad/s, cold from rest; "
             f"drive on {1e3 * result['on_s']:g} ms (measured after {1e3 * result['settle_s']:g} ms), then off "
             f"{1e3 * result['off_s']:g} ms.", "", "## Uncertain parameters", ""]
    lines += _table(["parameter", "default", "plausible range", "sampled", "why"],
                    [[f"`{key}`", _g(p["default"]), f"{_g(p['lo'])} – {_g(p['hi'])}",
                      "log-uniform" if p["log_uniform"] else "uniform", p["why"]]
                     for key, p in result["parameters"].items()])
    lines += ["", "## Bands: median [5 %, 95 %] of the samples; the run at the case's own values", ""]
    for start in STARTS:
        lines += [f"### {start} start", ""]
        lines += _table(["output", *cases, "thesis"],
                        [[OUTPUTS[name], *(_band(result["statistics"][start][case][name]) for case in cases),
                          _references(name)] for name in OUTPUTS])
        lines.append("")
    noise = 1.96 / math.sqrt(max(result["samples"] - 1, 1))
    lines += ["## Sensitivities", "",
              f"Spearman ρ of each output with each parameter, pooled over the cases (the output ranked within "
              f"its case; every case sees the same draws); with {result['samples']} samples, |ρ| < {noise:.2f} "
              f"is what an input without effect gives 95 % of the time.", ""]
    for start in STARTS:
        lines += [f"### {start} start", ""]
        rows = []
        for name in OUTPUTS:
            ranked = [(key, rho) for key, rho in result["ranking"][start][name].items() if math.isfinite(rho)]
            rows.append([OUTPUTS[name], *(f"`{key}` {rho:+.2f}" for key, rho in ranked[:TOP_PARAMETERS])]
                        + [""] * (TOP_PARAMETERS - min(len(ranked), TOP_PARAMETERS)))
        lines += _table(["output", *(f"#{k + 1}" for k in range(TOP_PARAMETERS))], rows)
        lines.append("")
    return "\n".join(lines)
