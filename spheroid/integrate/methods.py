"""Names of the time integrators of :func:`spheroid.solver.simulate` (importing this is free).

``BDF-DAE`` (the default) is the package's own variable-order BDF on the growth/equilibrium DAE
(:mod:`spheroid.integrate.dae`); ``IDA`` is SUNDIALS' DAE integrator on the same system (:mod:`spheroid.integrate.ida`,
optional scikit-sundae); the others are scipy's integrators on the nested formulation, in which
every evaluation of the growth rates solves the elastic equilibrium (the implicit ones with the
analytic Jacobian).
"""

__all__ = ["METHODS", "IMPLICIT_METHODS"]

METHODS = ("BDF-DAE", "IDA", "BDF", "Radau", "LSODA", "RK45", "DOP853", "RK23")
#: scipy's implicit integrators, which take the Jacobian
IMPLICIT_METHODS = ("BDF", "Radau", "LSODA")
