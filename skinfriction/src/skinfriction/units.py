"""Optional ``pint`` support: accept quantities on input, return them on request.

``pint`` is not a dependency.  :func:`magnitude` turns a pint Quantity into
a float array in the unit the API expects (plain numbers pass unchanged and
are taken to be in that unit); :func:`registry_of` remembers the registry
of the first Quantity seen, so results can be returned in the same registry
(:func:`to_quantity`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["is_quantity", "magnitude", "registry_of", "to_quantity", "pint_unit"]

_PINT_UNITS = {"-": "dimensionless", "K": "kelvin", "Pa": "pascal", "m": "meter", "m_s": "meter/second",
               "kg_m3": "kilogram/meter**3", "W_m2": "watt/meter**2", "kg_m2s": "kilogram/(meter**2*second)",
               "deg": "degree", "km": "kilometer"}


def is_quantity(value: Any) -> bool:
    """True for a pint Quantity (duck-typed: has ``to`` and ``magnitude``)."""
    return hasattr(value, "to") and hasattr(value, "magnitude") and hasattr(value, "units")


def pint_unit(suffix: str) -> str:
    """Pint spelling of a field-name unit suffix (``W_m2`` -> ``watt/meter**2``)."""
    return _PINT_UNITS.get(suffix, suffix)


def magnitude(name: str, value: Any, unit: str) -> Any:
    """Magnitude of ``value`` in ``unit`` (a field-name suffix such as ``K`` or ``m``).

    Raises ValueError naming ``name`` if a Quantity has incompatible units.
    """
    if value is None or not is_quantity(value):
        return value
    try:
        return np.asarray(value.to(pint_unit(unit)).magnitude, dtype=float)
    except Exception as exc:  # pint.DimensionalityError and friends
        raise ValueError(f"{name} must be given in units of {pint_unit(unit)} (got {value.units})") from exc


def registry_of(*values: Any) -> Any:
    """The unit registry of the first pint Quantity among ``values`` (None if none)."""
    for v in values:
        if is_quantity(v):
            return getattr(v, "_REGISTRY", None)
    return None


def to_quantity(value: Any, unit: str, registry: Any = None) -> Any:
    """``value`` as a pint Quantity in ``unit`` (suffix), in ``registry`` or pint's default."""
    if registry is None:
        import pint

        registry = pint.get_application_registry()
    return registry.Quantity(value, pint_unit(unit))
