"""The resolved model: the thesis's method, the ~120 kHz wave resolved in time.

:mod:`~trum_ros.model.resolved.rhs` (the numba right-hand side),
:mod:`~trum_ros.model.resolved.rk4` (the fixed-step Runge–Kutta loop),
:mod:`~trum_ros.model.resolved.integrator` (runs from a state, energy balance) and
:mod:`~trum_ros.model.resolved.stepper` (the streaming stepper). The package exports the
stepper and the runs; the numba kernels stay in their modules.
"""

from trum_ros.model.resolved.integrator import ResolvedRun, energy_balance, simulate_resolved
from trum_ros.model.resolved.stepper import ResolvedStepper

__all__ = ["ResolvedRun", "ResolvedStepper", "energy_balance", "simulate_resolved"]
