"""dlsm: the Distinct Lattice Spring Model engine from Python.

The compiled part (dlsm._dlsm) is the library itself: the case reader (load_case, parse_case: the same
validation and messages as `dlsm run`, InputError as dlsm.InputError), `dlsm check` (Case.check) and the run
loop (Simulation: stages, steps, callbacks every k steps, checkpoints), with the state as NumPy views.
This file adds what is plain Python: reading the histories a run writes.
"""
import csv
import os

import numpy as np

from ._dlsm import (Case, InputError, RuntimeError, Simulation, kernel, load_case, parse_case, resume_case,
                    set_log_level, set_threads)

__all__ = ["Case", "InputError", "RuntimeError", "Simulation", "kernel", "load_case", "parse_case", "resume_case",
           "set_log_level", "set_threads", "read_history", "history"]


def read_history(path):
    """A history CSV (history.csv, broken_bonds.csv, or a run's directory for history.csv) as a dict of NumPy
    arrays, one per column (float columns as float64, the stage names as str)."""
    if os.path.isdir(path):
        path = os.path.join(path, "history.csv")
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    header, body = rows[0], rows[1:]
    out = {}
    for k, name in enumerate(header):
        col = [r[k] for r in body]
        try:
            out[name] = np.array([float(x) for x in col], dtype=np.float64)
        except ValueError:
            out[name] = np.array(col, dtype=str)
    return out


def history(sim, out):
    """The history of a running Simulation `sim` whose output directory is `out` (flushed first)."""
    sim.flush()
    return read_history(out)
