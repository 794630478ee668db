"""`trum bench`: speed of the integrators, as ratios against a baseline run in the same process."""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from trum_ros.cli.arguments import positive_float
from trum_ros.cli.examples import Example, render_epilog
from trum_ros.model.resolved.rhs import rhs
from trum_ros.model.layout import N_AUX, N_STATE
from trum_ros.model.params import load_params
from trum_ros.model.reference import rhs_reference
from trum_ros.model.resolved import simulate_resolved
from trum_ros.model.runs import stepper_class
from trum_ros.model.system import MotorSystem

HELP = ("benchmark the resolved integrator against scipy.integrate.solve_ivp on the NumPy reference, "
        "the averaged integrator against the resolved one, or the sensed servo loop at 26.4 kHz")
#: Fewer contact nodes and shorter runs: what the test gives every bench example.
_QUICK_RESOLVED = ("--nodes-radial", "1", "--nodes-per-tooth", "2")
_QUICK_AVERAGED = ("--resolved-ms", "1", "--set", "contact.nodes_per_tooth=2", "--set", "contact.nodes_radial=1")
RESOLVED = Example("trum bench resolved", "40,000 contact nodes, as in the thesis; solve_ivp at 864",
                   quick=(*_QUICK_RESOLVED, "--numba-ms", "0.05", "--scipy-ms", "0.001"))
EXAMPLES = (
    RESOLVED,
    Example("trum bench resolved --numba-ms 0.2 --scipy-ms 0.002 --json",
            replace={"--numba-ms": "0.05", "--scipy-ms": "0.001"}, quick=_QUICK_RESOLVED),
    Example("trum bench averaged", "real-time factors of both integrators, default config, 1 ms chunks",
            quick=("--averaged-ms", "5", *_QUICK_AVERAGED)),
    Example("trum bench averaged --config config/thesis_case3.yaml --averaged-ms 100",
            replace={"--averaged-ms": "5"}, quick=_QUICK_AVERAGED),
    Example("trum bench averaged --set averaged.output_rate_Hz=20000", "samples up to 10 kHz, no drive line",
            quick=("--averaged-ms", "5", *_QUICK_AVERAGED)),
    Example("trum bench servo", "the compiled servo loop on the VCM (1000 revolutions) and the TRUM (20)",
            quick=("--vcm-revolutions", "2", "--trum-revolutions", "1", "--python-revolutions", "0",
                   "--node-seconds", "1")),
    Example("trum bench servo --trum-revolutions 1000 --json", "the issue's 8.33 s on the TRUM, as JSON",
            replace={"--trum-revolutions": "1"},
            quick=("--vcm-revolutions", "2", "--python-revolutions", "0", "--node-seconds", "1")),
)
EPILOG = render_epilog(EXAMPLES)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", choices=("resolved", "averaged", "servo"),
                        help="integrator to benchmark, or the sensed servo loop")
    parser.add_argument("--config", default=None, help="parameter YAML (default: packaged default)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="averaged: override one parameter of both models, e.g. "
                             "--set averaged.quiet_time_step_s=2e-4 (repeatable)")
    parser.add_argument("--nodes-radial", type=int, default=10, help="radial nodes per tooth (default 10)")
    parser.add_argument("--nodes-per-tooth", type=int, default=111,
                        help="circumferential nodes per tooth (default 111: 36·10·111 = 39,960 nodes)")
    parser.add_argument("--numba-ms", type=positive_float, default=0.5, help="simulated ms for the numba run (default 0.5)")
    parser.add_argument("--scipy-ms", type=positive_float, default=0.005,
                        help="simulated ms for both solvers in the head-to-head (default 0.005)")
    parser.add_argument("--scipy-nodes", choices=("default", "bench"), default="default",
                        help="node grid of the head-to-head: the config's (default, 864 nodes) or the "
                             "benchmark's (solve_ivp then takes about an hour)")
    parser.add_argument("--method", default="LSODA", choices=("LSODA", "BDF", "RK45"),
                        help="solve_ivp method of the baseline (default LSODA)")
    parser.add_argument("--averaged-ms", type=positive_float, default=500.0,
                        help="averaged: simulated ms of the averaged model (default 500)")
    parser.add_argument("--resolved-ms", type=positive_float, default=20.0,
                        help="averaged: simulated ms of the resolved model beside it (default 20)")
    parser.add_argument("--vcm-revolutions", type=int, default=1000,
                        help="servo: revolutions (220 samples each) of track following on the VCM (default 1000)")
    parser.add_argument("--trum-revolutions", type=int, default=20,
                        help="servo: revolutions on the TRUM's averaged model (default 20; 1000 is 8.33 s simulated)")
    parser.add_argument("--python-revolutions", type=int, default=1,
                        help="servo: revolutions of the per-sample Python loop beside each, for the ratio (default 1)")
    parser.add_argument("--node-seconds", type=float, default=3.0, metavar="S",
                        help="servo: wall seconds of a realtime sim node with trum-pi in its own loop (default 3; "
                             "0: not measured)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")


def _steady_state(config) -> np.ndarray:
    """A state with the wave built up and the rotor spinning (node count does not enter it)."""
    params = load_params(config, ["solver.initial_spin_rad_s=-65"])
    return simulate_resolved(MotorSystem.from_params(params), 1.5e-3).states[-1].copy()


def ns_per_node_evaluation(system: MotorSystem, y: np.ndarray, repeats: int) -> float:
    """Mean wall time of one right-hand-side evaluation per contact node."""
    dy, aux = np.empty(N_STATE), np.empty(N_AUX)
    rhs(y, system.packed, system.nodes.table, dy, aux)
    start = time.perf_counter()
    for _ in range(repeats):
        rhs(y, system.packed, system.nodes.table, dy, aux)
    return (time.perf_counter() - start) / repeats / system.nodes.count * 1e9


def scipy_wall_s(system: MotorSystem, y0: np.ndarray, duration_s: float, method: str) -> tuple[float, int]:
    """Wall time and RHS evaluations of solve_ivp on the NumPy reference."""
    from scipy.integrate import solve_ivp

    def f(_t, y):
        return rhs_reference(y, system.packed, system.nodes.table)[0]

    start = time.perf_counter()
    sol = solve_ivp(f, (0.0, duration_s), y0, method=method, rtol=1e-6, atol=1e-12)
    return time.perf_counter() - start, int(sol.nfev)


def streaming_speed(model: str, config, duration_s: float, overrides: list[str]) -> dict[str, float]:
    """Simulated seconds per wall second of ``model`` stepped in 1 ms chunks (as the sim node
    does) from a spinning start, after a 20 ms warm-up: integration alone, and with the
    output samples."""
    stepper = stepper_class(model)(load_params(config, ["solver.initial_spin_rad_s=-65", *overrides]))
    stepper.advance(20e-3)
    integrate = 0.0
    start = time.perf_counter()
    for _ in range(max(1, int(round(duration_s / 1e-3)))):
        stepper.advance(1e-3)
        integrate += stepper.last_wall_s
    total = time.perf_counter() - start
    return {"simulated_s": duration_s, "integration_real_time_factor": duration_s / integrate,
            "real_time_factor": duration_s / total}


def run_averaged(args: argparse.Namespace) -> int:
    averaged = streaming_speed("averaged", args.config, args.averaged_ms * 1e-3, args.overrides)
    resolved = streaming_speed("resolved", args.config, args.resolved_ms * 1e-3, args.overrides)
    figures = {"averaged": averaged, "resolved": resolved,
               "ratio": averaged["real_time_factor"] / resolved["real_time_factor"]}
    if args.json:
        print(json.dumps(figures, indent=2))
        return 0
    for name, f in (("averaged", averaged), ("resolved", resolved)):
        print(f"{name:9s} {f['simulated_s'] * 1e3:6.0f} ms simulated: {f['real_time_factor']:8.3f}x real time "
              f"with output samples, {f['integration_real_time_factor']:8.3f}x integration alone")
    print(f"averaged / resolved                {figures['ratio']:.1f}x")
    return 0


def run_servo(args: argparse.Namespace) -> int:
    from trum_ros.servo.loop_speed import loop_speed

    motor = load_params(args.config, args.overrides)
    vcm = loop_speed("vcm", args.vcm_revolutions, args.python_revolutions, repeats=3).as_dict()
    trum = loop_speed("trum", args.trum_revolutions, args.python_revolutions, motor).as_dict()
    node = None
    if args.node_seconds > 0:
        from trum_ros.nodes.sim.speed import inloop_realtime_speed

        node = inloop_realtime_speed(args.node_seconds)
    figures = {"trum_in_process_rtf": trum["rtf"], "vcm_in_process_rtf": vcm["rtf"],
               "trum_in_process_cpu_rtf": trum["cpu_rtf"], "vcm_in_process_cpu_rtf": vcm["cpu_rtf"],
               "node_realtime_rtf_mean": node and node["rtf_mean"], "node_realtime_rtf_p1": node and node["rtf_p1"],
               "vcm": vcm, "trum": trum, "node": node}
    if args.json:
        print(json.dumps(figures, indent=2))
        return 0
    for f in (vcm, trum):
        python = "" if f["python_path_rtf"] is None else f", per-sample Python loop {f['python_path_rtf']:.4g}x"
        print(f"{f['plant']:4s} {f['controller']:8s} {f['simulated_s']:7.3f} s simulated: {f['rtf']:9.4g}x real time "
              f"(per CPU second {f['cpu_rtf']:.4g}x; with generating the disturbances "
              f"{f['rtf_with_disturbances']:.4g}x, {f['cpu_rtf_with_disturbances']:.4g}x){python}")
        split = ", ".join(f"{k} {v:.3g}" for k, v in f["us_per_sample_cpu"].items())
        print(f"     CPU µs per sample: {split}")
        if f["model_evaluations_per_sample"] is not None:
            print(f"     the model: {f['model_evaluations_per_sample']:.1f} right-hand-side evaluations per sample "
                  f"at {f['model_evaluation_us_cpu']:.1f} CPU µs each")
    if node is not None:
        print(f"sim node, realtime, trum-pi in its loop: {node['simulated_s'] * 1e3:.1f} ms simulated in "
              f"{node['wall_s']:.1f} s: real-time factor mean {node['rtf_mean']:.4g}, 1st percentile "
              f"{node['rtf_p1']:.4g} (over 0.1 s windows)")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.model == "averaged":
        return run_averaged(args)
    if args.model == "servo":
        return run_servo(args)
    y0 = _steady_state(args.config)
    params = load_params(args.config, [f"contact.nodes_radial={args.nodes_radial}",
                                       f"contact.nodes_per_tooth={args.nodes_per_tooth}"])
    system = MotorSystem.from_params(params)
    ns_node = ns_per_node_evaluation(system, y0, repeats=max(3, int(2e7 / system.nodes.count)))
    numba_run = simulate_resolved(system, args.numba_ms * 1e-3, state=y0.copy(), chunk_s=1.0)
    rival = system if args.scipy_nodes == "bench" else MotorSystem.from_params(load_params(args.config))
    head_to_head = simulate_resolved(rival, args.scipy_ms * 1e-3, state=y0.copy(), chunk_s=1.0)
    scipy_s, nfev = scipy_wall_s(rival, y0.copy(), args.scipy_ms * 1e-3, args.method)
    figures = {
        "contact_nodes": system.nodes.count,
        "head_to_head_contact_nodes": rival.nodes.count,
        "steps_per_period": params.solver.steps_per_period,
        "ns_per_node_evaluation": ns_node,
        "numba_wall_s_per_simulated_ms": numba_run.wall_s / args.numba_ms,
        "head_to_head_simulated_ms": args.scipy_ms,
        "numba_wall_s": head_to_head.wall_s,
        f"scipy_{args.method}_wall_s": scipy_s,
        f"scipy_{args.method}_rhs_evaluations": nfev,
        "speedup_over_scipy": scipy_s / head_to_head.wall_s,
    }
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        print(f"contact nodes                      {system.nodes.count}")
        print(f"ns per contact-node evaluation     {ns_node:.2f}")
        print(f"wall s per simulated ms (numba)    {figures['numba_wall_s_per_simulated_ms']:.3f}")
        print(f"head-to-head over {args.scipy_ms} ms at {rival.nodes.count} nodes: numba {head_to_head.wall_s:.3f} s, "
              f"solve_ivp {args.method} {scipy_s:.3f} s ({nfev} RHS evaluations)")
        print(f"speed-up over solve_ivp            {figures['speedup_over_scipy']:.1f}x")
    return 0
