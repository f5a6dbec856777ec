"""Workflows on one scenario: solve, verify by independent propagation, simulate.

- :mod:`~tetheropt.workflows.solve`     scenario -> NLP -> IPOPT (-> refinement) -> verification -> result
- :mod:`~tetheropt.workflows.verify`    independent DOP853 propagation of the optimal controls
- :mod:`~tetheropt.workflows.simulate`  open-loop propagation of given controls
- :mod:`~tetheropt.workflows.model_gap` control model vs truth simulator under the same held tensions
"""
