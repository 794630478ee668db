"""The averaged model: the resolved model's physics averaged over one wave period.

One module per job: :mod:`~trum_ros.model.averaged.arcs` (where each contact node touches
the face over a period), :mod:`~trum_ros.model.averaged.flat_face` (the flat face's
node-parallel sums), :mod:`~trum_ros.model.averaged.contact` (contact means on any face
and the right-hand side), :mod:`~trum_ros.model.averaged.linearisation` (the contact's
stiffness and slip damping), :mod:`~trum_ros.model.averaged.rosenbrock` (the Rosenbrock-W
integrator), :mod:`~trum_ros.model.averaged.samples` (output samples rebuilt from the
steps) and :mod:`~trum_ros.model.averaged.stepper` (the streaming stepper). The package
exports the stepper and the run from rest; the numba kernels stay in their modules.
"""

from trum_ros.model.averaged.stepper import AveragedStepper, averaged_system, simulate_averaged

__all__ = ["AveragedStepper", "averaged_system", "simulate_averaged"]
