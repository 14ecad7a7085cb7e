"""The discrete model: parameters, grid and discretisation, state layout, elastic equilibrium,
the homogeneous limits, initial states and named scenarios."""
