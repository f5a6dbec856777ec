"""Results as data: :mod:`tetheropt.io.results` (the result object, atomic JSON + CSV save/load).

Depends on nothing else in tetheropt; every other layer may use it.
"""
