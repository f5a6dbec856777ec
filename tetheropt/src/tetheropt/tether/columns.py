"""The column dictionary of result tables: unit and meaning of every CSV column.

Columns are named after the model's state layout (:mod:`tetheropt.tether.model`): ``j`` is a
segment (1 = the upper one, from the mother to the actuator mass; ``n`` = the tip segment),
``{state}`` one of ``theta{j}``, ``Lambda{j}``, ``dtheta{j}``, ``dLambda{j}``. Nondimensional
units are the note's: time ``nu = omega t`` (rad of the mother's orbit), lengths in the
reference length ``L``, tensions in ``m_1 omega^2 L``; their values in seconds, km, m/s and N
are in every result's ``summary.units``. :data:`COLUMNS` is the one source of this dictionary:
result.json carries it (``columns``) and the README's table is checked against it.
"""

from __future__ import annotations

import re
from typing import Mapping, Optional

#: (pattern, unit, meaning); ``{j}`` is a segment number, ``{state}`` a state column name
COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("nu", "rad", "nondimensional time: the mother's orbit angle from the nominal rendezvous, nu = omega t "
     "(1 rad = units.time_unit_s seconds)"),
    ("time_min", "min", "time from the nominal rendezvous"),
    ("theta{j}", "rad", "angle of segment j from the local vertical (nadir); positive swings its lower end "
     "behind the mother"),
    ("Lambda{j}", "L", "length of segment j in reference lengths, l_j / L (L = units.length_unit_km)"),
    ("dtheta{j}", "rad/rad", "angle rate of segment j, d theta_j / d nu"),
    ("dLambda{j}", "L/rad", "length rate of segment j, d Lambda_j / d nu (x units.speed_unit_m_s = reel rate in m/s)"),
    ("length{j}_km", "km", "length of segment j"),
    ("reel_rate{j}_m_s", "m/s", "reel rate of segment j, d l_j / d t (positive: paying out)"),
    ("distance_m", "m", "capture mass to payload distance at the state nodes (collocated solution)"),
    ("distance_coll_m", "m", "capture mass to payload distance of the collocated solution (state polynomials)"),
    ("distance_prop_m", "m", "capture mass to payload distance of the independent propagation"),
    ("u{j}", "m_1 omega^2 L", "nondimensional tension of segment j (x units.tension_unit_N = newtons): in "
     "controls.csv the commanded values (constant: held from this row's nu to the next; linear: the values at the "
     "breaks; polynomial: the node values), in dense.csv the tension as applied (clipped to the bounds)"),
    ("u{j}_transcribed", "m_1 omega^2 L", "polynomial tensions only: the transcribed polynomial of segment j on "
     "the dense grid, unclipped (where it leaves the bounds it is not a tension a tether can apply)"),
    ("tension{j}_N", "N", "tension of segment j"),
    ("costate_{state}", "L^2 rad per unit of the state", "costate of that state along the flown trajectory: the "
     "adjoint ODE integrated backwards (DOP853) along the independent propagation, lambda(nu_f) = 0"),
    ("covector_{state}", "L^2 rad per unit of the state", "the NLP's costate estimate of that state (covector "
     "mapping lambda = -nu / w of the defect multipliers) at the collocation points (polynomial tensions)"),
    ("sigma_u{j}", "L^2 per unit of u_j", "switching function of segment j along the flown trajectory, "
     "dH/du_j = lambda^T df/du_j: a minimising tension is at its lower bound where it is > 0, at its upper "
     "bound where it is < 0"),
    ("{state}_coll", "as {state}", "that state on the dense grid, from the collocated solution (state polynomials)"),
    ("{state}_prop", "as {state}", "that state on the dense grid, from the independent propagation"),
)

_STATE = r"(?:theta|Lambda|dtheta|dLambda)\d+"


def _regex(pattern: str) -> re.Pattern:
    rx = re.escape(pattern).replace(r"\{j\}", r"\d+").replace(r"\{state\}", _STATE)
    return re.compile(f"^{rx}$")


_COMPILED = [(_regex(p), p, unit, meaning) for p, unit, meaning in COLUMNS]


def column_info(name: str) -> Optional[dict[str, str]]:
    """``{"pattern", "unit", "meaning"}`` of column ``name``, or None for a column not in the
    dictionary."""
    for rx, pattern, unit, meaning in _COMPILED:
        if rx.match(name):
            return {"pattern": pattern, "unit": unit, "meaning": meaning}
    return None


def describe_tables(tables: Mapping[str, Mapping[str, object]]) -> dict[str, dict[str, dict[str, str]]]:
    """The dictionary entries of every column of ``tables`` (``{table: {column: info}}``), as
    stored in result.json; raises ``KeyError`` for a column the dictionary does not know, so
    that no column is written without its unit."""
    out: dict[str, dict[str, dict[str, str]]] = {}
    for table, columns in tables.items():
        out[table] = {}
        for name in columns:
            info = column_info(name)
            if info is None:
                raise KeyError(f"column {name!r} of table {table!r} is not in the column dictionary (tether.columns)")
            out[table][name] = {"unit": info["unit"], "meaning": info["meaning"]}
    return out


__all__ = ["COLUMNS", "column_info", "describe_tables"]
