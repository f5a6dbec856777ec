"""Scenario files: defaults, the shipped note scenario, validation errors naming the key."""

import math

import pytest

from tetheropt.cli.main import default_scenario_text
from tetheropt.tether.scenario import Scenario, ScenarioError, load_scenario


def test_shipped_note_scenario_equals_defaults(tmp_path):
    path = tmp_path / "note.toml"
    path.write_text(default_scenario_text())
    assert load_scenario(path) == Scenario()


def test_note_values_and_derived_units():
    sc = Scenario()
    assert (sc.mother_radius_km, sc.payload_radius_km, sc.reference_length_km) == (6870.0, 6770.0, 50.0)
    assert sc.mass_ratio == pytest.approx(0.66)
    assert sc.tension_bounds == (0.001, 200.0) and sc.degree == 50
    assert (sc.nu_start_rad, sc.nu_end_rad) == (-0.5, 0.5)
    # the note: a 1 rad window is "approximately 15 min"
    assert sc.time_unit_s / 60 == pytest.approx(15.0, rel=0.01)
    assert sc.tension_unit_n == pytest.approx(660 * sc.omega**2 * 50e3)
    assert sc.capture_node == 1 and sc.updated({"tether.capture": "tip"}).capture_node == 2


def test_guess_lengths_put_capture_mass_on_payload_orbit():
    assert Scenario(capture="am").guess_lengths() == (2.0, 1.0)
    assert Scenario(capture="tip").guess_lengths() == (1.0, 1.0)
    assert Scenario(masses_kg=(1, 1, 1), capture="2").guess_lengths() == (1.0, 1.0, 1.0)


def test_roundtrip_dict():
    sc = Scenario(capture="tip", masses_kg=(100.0, 200.0, 300.0), degree=20)
    assert Scenario.from_dict(sc.to_dict()) == sc


@pytest.mark.parametrize(
    "text, key",
    [
        ("[orbit]\nmother_radius_km = -1.0", "orbit.mother_radius_km"),
        ("[orbit]\npayload_radius_km = 6900.0", "orbit.payload_radius_km"),
        ("[orbit]\npayload_radius_km = 6870.0", "orbit.payload_radius_km"),
        ("[window]\nnu_start_rad = 0.5\nnu_end_rad = 0.5", "window.nu_end_rad"),
        ("[tether]\ntension_bounds = [5.0, 1.0]", "tether.tension_bounds"),
        ("[tether]\nlength_bounds_km = [100.0, 10.0]", "tether.length_bounds_km"),
        ("[tether]\ntension_bounds = [-1.0, 1.0]", "tether.tension_bounds"),
        ("[tether]\nmasses_kg = [100.0, -3.0]", "tether.masses_kg"),
        ("[tether]\ncapture = \"middle\"", "tether.capture"),
        ("[tether]\ncapture = 3", "tether.capture"),
        ("[tether]\nfoo = 1", "tether.foo"),
        ("[orbits]\nmother_radius_km = 1.0", "orbits"),
        ("[mesh]\ndegree = 1", "mesh.degree"),
        ("[mesh]\ndegree = 5.5", "mesh.degree"),
        ("[mesh]\nscheme = \"cheb\"", "mesh.scheme"),
        ("[orbit]\nmother_radius_km = \"big\"", "orbit.mother_radius_km"),
        ("[initial]\nlength_rates = \"sometimes\"", "initial.length_rates"),
        ("[guess]\nlengths_km = [1.0]", "guess.lengths_km"),
        # design-study options (tests/test_design_options.py)
        ("[tether]\nmass_ratio_bounds = [1.0]", "tether.mass_ratio_bounds"),
        ("[tether]\nmass_ratio_bounds = [2.0, 1.0]", "tether.mass_ratio_bounds"),
        ("[tether]\nmass_ratio_bounds = [0.0, 1.0]", "tether.mass_ratio_bounds"),
        ("[tether]\nmasses_kg = [100.0]\nmass_ratio_bounds = [0.1, 1.0]", "tether.mass_ratio_bounds"),
        ("[tether]\ntotal_length_max_km = -1.0", "tether.total_length_max_km"),
        ("[tether]\ntotal_length_max_km = 0.7", "tether.total_length_max_km"),  # < 2 x 0.5 km
        ("[tether]\nreel_rate_max_m_s = -5.0", "tether.reel_rate_max_m_s"),
        ("[tether]\nactuator_mass = \"no\"", "tether.actuator_mass"),
        ("[initial]\nlength_rates = \"bounded\"", "initial.length_rate_bound_m_s"),
        ("[initial]\nlength_rate_bound_m_s = -1.0", "initial.length_rate_bound_m_s"),
    ],
)
def test_invalid_scenarios_name_the_key(tmp_path, text, key):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
        load_scenario(path)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[orbit\n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(bad)


def test_updated_rejects_unknown_keys():
    with pytest.raises(ScenarioError, match="unknown scenario key 'orbit.degree'"):
        Scenario().updated({"orbit.degree": 3})
    assert Scenario().updated({"window.nu_end_rad": 0.3}).nu_end_rad == 0.3
    assert math.isclose(Scenario().updated({"tether.masses_kg": [1.0, 2.0]}).mass_ratio, 0.5)
