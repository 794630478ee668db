#!/usr/bin/env python3
"""Endurance run of the ``sim`` node: realtime, recording on, RSS and real-time factor over time.

The sim runs in a process of its own (``trum sim --no-demo --record ...``) driven at
50 V / 90° / 121 kHz; every ``--every`` s this prints its resident memory, the real-time
factor and the recording backlog from its ``/diagnostics``, and at the end the RSS growth
between the first and the last quarter of the run (the baseline of the same run) and the
log's size. The log holds every published topic (``--record-samples``: every model sample
too). It is deleted unless ``--keep``. Before the soak the model runs offline for
``--baseline-seconds`` in 1 s windows: how steadily the host runs a busy thread, the
baseline of the soak's 1st-percentile real-time factor.

Example::

    tools/soak_node.py --duration 600
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_node import Probe, offline_periods_per_s, rss_MB, rtf_figures, start_sim, stop  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, required=True, metavar="S", help="soak length, s")
    parser.add_argument("--every", type=float, default=10.0, metavar="S", help="sampling interval, s")
    parser.add_argument("--model", default=None, help="averaged (default) or resolved")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--keep", action="store_true", help="keep the recorded log")
    parser.add_argument("--record-samples", action="store_true", help="the log holds every model sample too")
    parser.add_argument("--baseline-seconds", type=float, default=60.0, metavar="S",
                        help="the offline stepper's steadiness in 1 s windows first, s (default 60; 0: none)")
    args = parser.parse_args()
    baseline = offline_periods_per_s(args.model, args.overrides, args.baseline_seconds) if args.baseline_seconds else None
    folder = Path(tempfile.mkdtemp(prefix="trum_soak_"))
    log = folder / "soak.mcap"
    probe = Probe()
    sim = start_sim("realtime", args.model, args.overrides, record=str(log), record_samples=args.record_samples)
    samples = []
    try:
        probe.wait_matched()
        probe.publish_drive()
        probe.spin_for(2.0)  # settle in: the real-time factor's first window holds the start
        probe.diagnostics.clear()
        start = time.perf_counter()
        print(f"{'wall s':>8} {'sim s':>9} {'RSS MB':>8} {'RTF':>6} {'backlog':>8} {'log MB':>8}")
        while time.perf_counter() - start < args.duration:
            probe.spin_for(args.every)
            if sim.poll() is not None:
                raise SystemExit(f"the sim exited ({sim.returncode}): {sim.stderr.read()[-2000:]}")
            diag = probe.diagnostics[-1] if probe.diagnostics else {}
            row = (time.perf_counter() - start, float(diag.get("sim_time_s", "nan")), rss_MB(sim.pid),
                   float(diag.get("real_time_factor", "nan")), diag.get("record_backlog", "?"),
                   log.stat().st_size / 1e6 if log.exists() else 0.0)
            samples.append(row)
            print(f"{row[0]:8.0f} {row[1]:9.2f} {row[2]:8.1f} {row[3]:6.3f} {row[4]:>8} {row[5]:8.1f}", flush=True)
    finally:
        stop(sim)
        probe.close()
    if len(samples) >= 4:
        quarter = len(samples) // 4
        first = sum(r[2] for r in samples[:quarter]) / quarter
        last = sum(r[2] for r in samples[-quarter:]) / quarter
        print(f"RSS first quarter {first:.1f} MB, last quarter {last:.1f} MB: growth {last - first:+.1f} MB "
              f"({100 * (last / first - 1):+.1f} %)")
    rtf = rtf_figures(probe.diagnostics)
    print(f"real-time factor over the soak's 1 s windows: mean {rtf['rtf_mean']:.3f}, 1st percentile "
          f"{rtf['rtf_p1']:.3f} ({rtf['rtf_samples']} diagnostics)")
    if baseline is not None:
        print(f"baseline, the model offline over {baseline['windows']} windows of 1 s before the soak: 1st percentile "
              f"{baseline['window_p1']:.3f}, minimum {baseline['window_min']:.3f} of the median speed")
    print(f"log {log}: {log.stat().st_size / 1e6:.1f} MB" if log.exists() else "no log written")
    if not args.keep and log.exists():
        log.unlink()
        folder.rmdir()
    return 0


if __name__ == "__main__":
    sys.exit(main())
