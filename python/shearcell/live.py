"""A consistent view of a run file that its shearcell writer may be appending to.

The writer commits each flush into bytes a reader may already rely on; while it does, it holds an
exclusive lock on one byte far past the end of the file (Linux open-file-description locks), and a
reader holds the same lock shared while it opens the file and reads. Reading inside
`open_run_file` therefore sees one flush's state, and the writer waits (at most a minute) for the
reader to leave the block. Read what you need inside it: arrays copied out (`[:]`) stay valid
after it, h5py objects do not. (docs/run-file.md, "Reading a live run".)
"""
import contextlib
import fcntl
import os
import struct
import time

import h5py

# The byte the writer's commit lock covers (checkpoints/h5.cpp, kCommitLockByte).
_COMMIT_LOCK_BYTE = 1 << 62


def _flock(kind):
    # struct flock on Linux x86-64 / aarch64: short l_type, short l_whence, (pad), off_t l_start,
    # off_t l_len, pid_t l_pid, (pad).
    return struct.pack("hhxxxxqqixxxx", kind, os.SEEK_SET, _COMMIT_LOCK_BYTE, 1, 0)


@contextlib.contextmanager
def open_run_file(path, wait=60.0):
    """The run file `path` opened with h5py, read-only, as of one flush of its writer."""
    fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    locked = False
    try:
        deadline = time.monotonic() + wait
        while True:
            try:
                fcntl.fcntl(fd, fcntl.F_OFD_SETLK, _flock(fcntl.F_RDLCK))
                locked = True
                break
            except OSError as e:
                if e.errno not in (11, 13) or time.monotonic() > deadline:  # EAGAIN, EACCES: a commit
                    break
                time.sleep(0.002)
        # The writer holds HDF5's own lock on the file for its whole run: readers do without it.
        with h5py.File(path, "r", locking=False) as f:
            yield f
    finally:
        if locked:
            fcntl.fcntl(fd, fcntl.F_OFD_SETLK, _flock(fcntl.F_UNLCK))
        os.close(fd)
