#!/usr/bin/env python3
"""The tables of docs/thesis_comparison.md, from the runs its "How the numbers were made"
section lists (a report, not a test: it prints Markdown).

Reads ``RUNS/case{1..4}.json`` and ``RUNS/case{1..4}_scatter.json`` (``trum analyze
--json``) and the ``results.json`` of ``trum sweep`` in ``RUNS/cases``, ``RUNS/cases_cold``,
``RUNS/preload``, ``RUNS/height``, ``RUNS/height_retuned``, ``RUNS/span``,
``RUNS/span_retuned`` and ``RUNS/mc`` and prints the thesis's Tables 6.2-6.5 side by side with
the model, the model's Table 6.6-6.7 rows, the speed-torque families and the Monte Carlo
bands. A missing input skips its table with a note.

Example::

    tools/thesis_tables.py runs > /tmp/tables.md
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

#: nm of axial motion per µrad of tilt: the thesis multiplies angles by a 20 mm moment arm
NM_PER_URAD = 20.0
DOFS = ("theta_x", "theta_y", "z", "x", "y", "tip_x", "tip_y", "tip_z")
ANGULAR = {"theta_x", "theta_y"}

#: Tables 6.2-6.5 of the thesis, nm (angles at 20 mm): ripple frequency, then per DOF the
#: ripple amplitude, the 119 kHz line and the other lines it lists ("-": none given)
THESIS_TABLES = {
    1: ("6.2", 1165.5, {
        "theta_x": ("-", "-", "30.93 kHz 0.3183; 128 kHz 0.001399"),
        "theta_y": ("-", "-", "30.93 kHz 157; 128 kHz 0.21886"),
        "z": ("-", "6.7", "-"),
        "x": ("54.72", "not detected", "88.4 Hz 0.3566"),
        "y": ("9.51", "not detected", "88.4 Hz 0.000754")}),
    2: ("6.3", 383.85, {
        "theta_x": ("-", "-", "30.93 kHz 0.6876; 128 kHz 0.001015"),
        "theta_y": ("-", "-", "30.93 kHz 119.6; 128 kHz 0.1695"),
        "z": ("-", "6.79", "-"),
        "x": ("220", "not detected", "88.4 Hz 0.256"),
        "y": ("37.45", "not detected", "88.4 Hz 0.00478")}),
    3: ("6.4", 1165.5, {
        "theta_x": ("-", "-", "30.93 kHz 3.34; 128 kHz 0.2299"),
        "theta_y": ("-", "-", "30.93 kHz 488.73; 128 kHz 0.683"),
        "z": ("-", "6.8", "-"),
        "x": ("79.7", "1.79", "-"),
        "y": ("16.78", "0.0264", "88.4 Hz 0.02352")}),
    4: ("6.5", 383.85, {
        "theta_x": ("-", "-", "30.93 kHz 2.2194; 128 kHz 0.003295"),
        "theta_y": ("-", "-", "30.93 kHz 356.1; 128 kHz 0.5393"),
        "z": ("-", "6.58", "-"),
        "x": ("341.49", "1.184", "88.4 Hz 0.8235"),
        "y": ("67", "0.02713", "88.4 Hz 0.01837")}),
}
OUTPUT_LABELS = {"ripple_radial_nm": "ripple radial (tip x)", "ripple_axial_nm": "ripple axial (tip z)",
                 "ultrasonic_radial_nm": "drive line radial (tip x)", "ultrasonic_axial_nm": "drive line axial (tip z)"}
STUDY_TITLES = {"preload": "preload (N)", "height": "tooth height (mm)", "span": "span",
                "height_retuned": "tooth height (mm)", "span_retuned": "span"}


def _g(value: float) -> str:
    return f"{value:.3g}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


def _load(path: Path) -> dict | None:
    return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None


def case_table(case: int, perfect: dict, scatter: dict) -> str:
    """One of Tables 6.2-6.5 beside the model's perfect-teeth and scattered-teeth runs."""
    number, f_ripple, thesis = THESIS_TABLES[case]
    f_drive = perfect["drive_frequency_Hz"] / 1e3
    header = ["DOF", f"thesis ripple @ {f_ripple} Hz", "model ripple (f, amplitude)", "thesis 119 kHz",
              f"model drive {f_drive:.0f} kHz, perfect teeth", f"model drive {f_drive:.0f} kHz, 10 nm scatter",
              "thesis other lines", "model strongest other line"]
    rows = []
    for dof in DOFS:
        scale = NM_PER_URAD if dof in ANGULAR else 1.0
        peaks, scattered = perfect["peaks"][dof], scatter["peaks"][dof]
        ripple = peaks["ripple"]
        model_ripple = ("none (band edge)" if ripple["at_band_edge"]
                        else f"{ripple['frequency_Hz']:.0f} Hz, {_g(scale * ripple['amplitude'])}")
        other = max(peaks["other_peaks"], key=lambda p: p["amplitude"])
        t_ripple, t_drive, t_other = thesis.get(dof, ("n/a", "n/a", "n/a"))
        name = f"{dof} (nm at 20 mm)" if dof in ANGULAR else dof
        rows.append([name, t_ripple, model_ripple, t_drive, _g(scale * peaks["drive_line_amplitude"]),
                     _g(scale * scattered["drive_line_amplitude"]), t_other,
                     f"{other['frequency_Hz'] / 1e3:.2f} kHz, {_g(scale * other['amplitude'])}"])
    return f"#### Case {case} (thesis Table {number})\n\n" + _table(header, rows)


def cases_table(result: dict) -> str:
    """The model's rows of Tables 6.6-6.7 (``trum sweep cases``)."""
    header = ["case", "spring", "imperfection", "teeth", "ripple f (Hz)", "ripple radial (tip x)",
              "ripple axial (tip z)", "drive radial (tip x)", "drive axial (tip z)", "rotor ripple x",
              "rotor ripple y", "spin (rad/s)"]
    rows = []
    for r in result["rows"]:
        edge = " (edge)" if r["ripple_radial_at_edge"] else ""
        rows.append([r["case"], r["spring"], r["imperfection"], r["teeth"], f"{r['ripple_frequency_Hz']:.0f}{edge}",
                     _g(r["ripple_radial_nm"]), _g(r["ripple_axial_nm"]), _g(r["ultrasonic_radial_nm"]),
                     _g(r["ultrasonic_axial_nm"]), _g(r["rotor_ripple_x_nm"]), _g(r["rotor_ripple_y_nm"]),
                     f"{r['omega_z_rad_s']:.1f}"])
    return _table(header, rows)


def speed_torque_table(name: str, result: dict) -> str:
    """One speed-torque family's summary (``trum sweep speed-torque``), magnitudes."""
    scale = 1e3 if name.startswith("height") else 1.0
    header = [STUDY_TITLES[name], "(0,4) mode (kHz)", "drive (kHz)", "no-load speed (rad/s)", "stall torque (mN·m)",
              "P_in at stall (W)", "peak output power (mW)", "peak efficiency (%)"]
    rows = [[f"{scale * s['value']:g}", f"{s['mode_frequency_Hz'] / 1e3:.1f}", f"{s['drive_frequency_Hz'] / 1e3:.1f}",
             f"{abs(s['no_load_speed_rad_s']):.4g}", _g(1e3 * abs(s["stall_torque_Nm"])),
             _g(s["stall_input_power_W"]), _g(1e3 * s["max_output_power_W"]), _g(100 * s["max_efficiency"])]
            for s in result["summary"]]
    return _table(header, rows)


def monte_carlo_table(result: dict) -> str:
    """Bands of the arm-tip amplitudes and the inputs ranked by Spearman's ρ."""
    header = ["arm-tip amplitude (nm)", "median", "5 %", "95 %", "max", "ranked inputs (Spearman ρ)"]
    rows = []
    for output, stats in result["statistics"].items():
        ranks = sorted(result["ranking"][output].items(), key=lambda kv: -abs(kv[1]))[:3]
        ranked = ", ".join(f"{key.split('.')[-1]} {rho:+.2f}" for key, rho in ranks)
        rows.append([OUTPUT_LABELS.get(output, output), _g(stats["median"]), _g(stats["p05"]), _g(stats["p95"]),
                     _g(stats["max"]), ranked])
    return _table(header, rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                     epilog="example: tools/thesis_tables.py runs > /tmp/tables.md",
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", type=Path, help="folder of the runs and studies")
    runs = parser.parse_args().runs
    parts = []
    for case in THESIS_TABLES:
        perfect, scatter = _load(runs / f"case{case}.json"), _load(runs / f"case{case}_scatter.json")
        parts.append(case_table(case, perfect, scatter) if perfect and scatter
                     else f"(case {case}: {runs}/case{case}.json or its _scatter.json missing)")
    sections = [("cases", cases_table), ("cases_cold", cases_table),
                *((n, lambda r, n=n: speed_torque_table(n, r)) for n in STUDY_TITLES),
                ("mc", monte_carlo_table)]
    for folder, render in sections:
        result = _load(runs / folder / "results.json")
        parts.append(f"### {folder}\n\n" + (render(result) if result else f"({runs}/{folder}/results.json missing)"))
    print("\n\n".join(parts))


if __name__ == "__main__":
    main()
