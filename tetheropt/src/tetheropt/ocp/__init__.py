"""The general method: optimal control by multi-interval pseudospectral collocation.

Knows nothing of tethers. Modules:

- :mod:`~tetheropt.ocp.problem`        :class:`OptimalControlProblem` (Bolza form, bounds, path/boundary constraints)
- :mod:`~tetheropt.ocp.collocation`    LGL / LGR nodes, weights, differentiation, barycentric interpolation (NumPy)
- :mod:`~tetheropt.ocp.mesh`           multi-interval meshes and the piecewise polynomials on them
- :mod:`~tetheropt.ocp.transcription`  the NLP (CasADi), IPOPT solve, costate estimates
- :mod:`~tetheropt.ocp.refine`         hp mesh refinement driven by measured errors
- :mod:`~tetheropt.ocp.settings`       settings applications expose (refinement defaults), no heavy imports
- :mod:`~tetheropt.ocp.costate`        Hamiltonian check of costate estimates
- :mod:`~tetheropt.ocp.examples`       classic problems with published optima (the method's test suite)
"""
