"""Presentation layer: writes CSV tables and PNG figures of computed results.

Sits on top of the computation (:mod:`.sweep`) and the figures
(:mod:`.plots`); nothing below imports it.  Every output folder is checked
before any work (:func:`~.tables.check_output_dir`), staged completely in a
temporary sibling folder and then moved into place, so a failure or a kill
leaves either the old output or the new one, never a half-written folder.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Sequence

from .plots import sweep_figure_png
from .sweep import SweepConfig, blowing_sweep, roughness_sweep
from .tables import check_output_dir, write_atomic

__all__ = ["SWEEP_FILES", "PLATE_FILES", "run_sweep", "write_folder"]

SWEEP_FILES: tuple[str, ...] = ("roughness_sweep.csv", "blowing_sweep.csv", "skinfriction_sweep.png")
PLATE_FILES: tuple[str, ...] = ("plate_smooth.csv", "plate_rough.csv", "plate_rough_blowing.csv",
                                "skinfriction_plate.png")


def write_folder(out_dir: Path, files: dict[str, bytes], *, force: bool) -> list[Path]:
    """Write ``files`` (name -> bytes) as the folder ``out_dir``, atomically as a whole.

    The files are written into a temporary folder beside ``out_dir``; an old
    ``out_dir`` (allowed only with ``force`` and only if it holds nothing but
    these names, see :func:`check_output_dir`) is renamed aside, the new
    folder renamed into place, then the old one removed.
    """
    out_dir = check_output_dir(out_dir, force=force, names=tuple(files))
    parent = out_dir.parent if str(out_dir.parent) else Path(".")
    parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(dir=parent, prefix=f".{out_dir.name}.new."))
    try:
        for name, data in files.items():
            write_atomic(stage / name, data)
        os.chmod(stage, 0o777 & ~_umask())
        old = None
        if out_dir.exists():
            old = Path(tempfile.mkdtemp(dir=parent, prefix=f".{out_dir.name}.old."))
            os.rmdir(old)
            os.replace(out_dir, old)
        os.replace(stage, out_dir)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    return [out_dir / name for name in files]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def run_sweep(
    cfg: SweepConfig,
    out_dir: Path,
    *,
    force: bool = False,
    figure: Callable[..., bytes] = sweep_figure_png,
) -> Sequence[Path]:
    """Compute both sweeps and write two CSV files and one PNG into ``out_dir``.

    The output folder is validated before the sweeps run: it must not exist
    (``FileExistsError``) unless ``force``, and must be writable (``ValueError``).
    """
    check_output_dir(out_dir, force=force, names=SWEEP_FILES)
    rough = roughness_sweep(cfg)
    blow = blowing_sweep(cfg)
    files = {
        SWEEP_FILES[0]: rough.to_csv().encode(),
        SWEEP_FILES[1]: blow.to_csv().encode(),
        SWEEP_FILES[2]: figure(rough, blow, cfg),
    }
    return write_folder(out_dir, files, force=force)
