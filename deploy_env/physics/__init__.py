"""The physics layer: a pure, compiled model of the deployment (state in, state out).

Modules, from the bottom up: ``local`` (work arrays on a compiled function's stack, views
that own nothing), ``geometry`` (hinge axes and stowed frames), ``params`` (the
parameter object and its packed layout), ``state`` (the packed state layout), ``kinematics``
(attitude algebra and the wings' frames), ``aero`` (strip-theory wings, fuselage and tail),
``dynamics`` (M u' = f, note Eq. 5), ``constraints`` (imposition and relaxation, note Eqs. 3-8,
14-15), ``rk4`` (the RK4 step), ``events`` (the event functions and their location inside a
step), ``integrator`` (RK4 with located events: the sub-steps, cuts, impacts and clutch
switches), ``records`` (the compiled record loop of a deployment's RK4 path), ``simulate``
(whole deployments, with a ``solve_ivp`` reference path).  Nothing
here imports gymnasium, torch or stable-baselines3 (``tests/test_layout.py`` checks it).
"""

from deploy_env.physics.params import AircraftParams
from deploy_env.physics.simulate import Result, Schedule, simulate

__all__ = ["AircraftParams", "Result", "Schedule", "simulate"]
