"""Reading shearcell run files and analysis results from Python (numpy and h5py from Debian; no
other dependency).

    import sys; sys.path.insert(0, "python")      # or PYTHONPATH=python
    from shearcell import open_run, load_result
    run = open_run("runs/gb-c")                   # also while the run is being written
    t, jy = run.walls(["t", "jy"]).values()
    res = load_result("runs/gb-c/stress.h5")

    from shearcell import open_run_file           # h5py itself, under the writer's lock
    with open_run_file("runs/gb-c/run.h5") as f:
        t = f["/log/walls/t"][:]

See docs/python.md.
"""
from .live import open_run_file
from .run import Config, Result, Run, RunFileError, Table, load_result, open_run

__all__ = ["open_run_file", "open_run", "load_result", "Run", "Config", "Table", "Result", "RunFileError"]
