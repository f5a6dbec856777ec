"""CLI: the cf table, the README example, errors, and the sweep output files."""

import csv
import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from skinfriction import skin_friction
from skinfriction.cli import main

README = Path(__file__).resolve().parents[1] / "README.md"
ROOT_README = Path(__file__).resolve().parents[2] / "README.md"


def _run(capsys, argv):
    rc = main(argv)
    out, err = capsys.readouterr()
    return rc, out, err


def test_cf_prints_table_matching_api(capsys):
    rc, out, err = _run(capsys, ["cf", "--mach", "3", "--re-x", "1e7", "--t-e", "220",
                                 "--t-w", "600", "--p-e", "20000", "--k-s", "1e-4",
                                 "--blowing", "0.001"])
    assert rc == 0  # T_w/T_r = 1.05 is a (hot) wall outside the data: warnings only
    assert all(line.startswith("skinfriction: warning: ") for line in err.splitlines())
    lines = out.splitlines()
    assert lines[0].split()[:3] == ["M", "Re_x", "T_w"] and "[K]" in lines[1]
    cf_printed = float(lines[2].split()[-1])
    res = skin_friction(3.0, 220.0, 600.0, re_x=1e7, p_e=2e4, k_s=1e-4, blowing=1e-3)
    assert cf_printed == pytest.approx(float(res.cf), rel=1e-4)
    assert "Re_k^c = 5" in out and "van-driest-ii" in out


def test_cf_broadcasts_lists(capsys):
    rc, out, _ = _run(capsys, ["cf", "--mach", "2", "4", "--re-x", "1e7", "--t-e", "220",
                               "--t-w", "300"])
    assert rc == 0 and len(out.splitlines()) == 2 + 2 + 2


def _example_block(path, start):
    text = path.read_text()
    return re.search(start + r"(?:(?!```console).)*```console\n(.*?)```", text, re.S)


@pytest.mark.parametrize("path, start", [(README, "<!-- cli-example:begin -->"),
                                          (README, "<!-- point-example:begin -->"),
                                          (ROOT_README, "<!-- skinfriction:begin -->")])
def test_readme_example_output_is_reproduced(capsys, path, start):
    if path == ROOT_README and not path.exists():
        pytest.skip("no top-level README in this checkout")
    block = _example_block(path, start)
    assert block, f"{path} lacks the skinfriction CLI example block"
    command, *expected = block.group(1).rstrip("\n").split("\n")
    assert command.startswith("$ skinfriction ")
    rc, out, _ = _run(capsys, shlex.split(command)[2:])
    assert rc == 0
    assert out.rstrip("\n").split("\n") == expected


@pytest.mark.parametrize(
    "extra, name",
    [
        (["--mach", "-2"], "mach"),
        (["--t-w", "0"], "t_w"),
        (["--k-s", "-1e-4", "--p-e", "2e4"], "k_s"),
        (["--re-x", "50"], "re_x"),
    ],
)
def test_cf_bad_input_reports_the_input(capsys, extra, name):
    args = {"--mach": "3", "--re-x": "1e7", "--t-e": "220", "--t-w": "600"}
    argv = ["cf"]
    for flag, value in args.items():
        if flag not in extra:
            argv += [flag, value]
    rc, out, err = _run(capsys, argv + extra)
    assert rc == 2 and out == ""
    assert re.search(rf"error: {name}\b", err)


def test_sweep_writes_csv_and_png_and_refuses_overwrite(tmp_path, capsys):
    out_dir = tmp_path / "sweep"
    rc, out, _ = _run(capsys, ["sweep", "--out", str(out_dir), "--points", "9"])
    assert rc == 0
    files = sorted(p.name for p in out_dir.iterdir())
    assert files == ["blowing_sweep.csv", "roughness_sweep.csv", "skinfriction_sweep.png"]
    assert (out_dir / "skinfriction_sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(out_dir / "roughness_sweep.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 3 * 9 and "log10_re_k" in rows[0] and "roughness_ratio" in rows[0]
    ratios = np.array([float(r["roughness_ratio"]) for r in rows])
    assert ratios.min() == 1.0 and ratios.max() > 1.5
    with open(out_dir / "blowing_sweep.csv") as fh:
        header = next(csv.reader(fh))
    assert header[:3] == ["blowing_rate_F", "b0", "ratio_couette"]

    before = {p.name: p.stat().st_mtime_ns for p in out_dir.iterdir()}
    rc, out, err = _run(capsys, ["sweep", "--out", str(out_dir), "--points", "9"])
    assert rc == 2 and "exists" in err and "--force" in err
    assert {p.name: p.stat().st_mtime_ns for p in out_dir.iterdir()} == before

    rc, _, _ = _run(capsys, ["sweep", "--out", str(out_dir), "--points", "5", "--force"])
    assert rc == 0
    assert sorted(p.name for p in out_dir.iterdir()) == files  # no temp files left behind
    with open(out_dir / "roughness_sweep.csv") as fh:
        assert len(list(csv.DictReader(fh))) == 3 * 5


def test_point_command_prints_friction_and_heating_with_units(capsys):
    rc, out, err = _run(capsys, ["point", "--altitude-km", "30", "--mach", "8", "--x-m", "0.05",
                                 "--t-w", "1000", "--k-s", "1e-4", "--blowing", "5e-4"])
    assert rc == 0
    lines = out.splitlines()
    head = lines[3].split()
    units = lines[4].split()
    assert head[:2] == ["x", "Re_x"] and "q_w" in head and "tau_w" in head
    assert units[head.index("q_w")] == "[kW/m^2]" and units[head.index("tau_w")] == "[Pa]"
    from skinfriction import surface_heating
    res = surface_heating(altitude_km=30, mach=8, x_m=0.05, t_w_K=1000, k_s_m=1e-4, blowing=5e-4)
    assert float(lines[5].split()[head.index("q_w")]) == pytest.approx(float(res.q_w_W_m2) / 1e3, rel=1e-3)
    assert "warning: perfect-gas:t_r_K" in err  # T_r = 2807 K


def test_point_on_a_cone_and_from_free_stream_values(capsys, tmp_path):
    csv_path = tmp_path / "point.csv"
    rc, out, _ = _run(capsys, ["point", "--t-inf", "220", "--p-inf", "2000", "--mach", "6", "--x-m",
                               "0.3", "1", "--t-w", "600", "--geometry", "sharp-cone",
                               "--cone-half-angle", "7", "--csv", str(csv_path)])
    assert rc == 0 and "shock" in out and "sharp-cone 7 deg" in out
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header[0] == "x_m" and "q_w_W_m2" in header and "t_r_K" in header


def test_plate_command_writes_csv_and_png(tmp_path, capsys):
    out_dir = tmp_path / "plate"
    argv = ["plate", "--altitude-km", "25", "--mach", "5", "--t-w", "800", "--k-s", "2e-3",
            "--blowing", "2e-3", "--x-max", "2", "--points", "12", "--out", str(out_dir)]
    rc, _, _ = _run(capsys, argv)
    assert rc == 0
    assert sorted(p.name for p in out_dir.iterdir()) == sorted(
        ["plate_smooth.csv", "plate_rough.csv", "plate_rough_blowing.csv", "skinfriction_plate.png"])
    with open(out_dir / "plate_rough_blowing.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 12 and float(rows[0]["blowing_F"]) == 2e-3 and "q_w_W_m2" in rows[0]
    assert (out_dir / "skinfriction_plate.png").read_bytes()[:4] == b"\x89PNG"
    rc, _, err = _run(capsys, argv)
    assert rc == 2 and "--force" in err
    rc, _, _ = _run(capsys, argv + ["--force"])
    assert rc == 0 and not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
