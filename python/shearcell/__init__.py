"""Reading shearcell run files from Python (numpy and h5py from Debian; no other dependency).

    import sys; sys.path.insert(0, "python")      # or PYTHONPATH=python
    from shearcell import open_run_file
    with open_run_file("runs/gb-c/run.h5") as f:  # also while the run is being written
        t = f["/log/walls/t"][:]

See docs/run-file.md ("Reading a live run").
"""
from .live import open_run_file

__all__ = ["open_run_file"]
