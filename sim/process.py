"""Process-wide tuning for a process that runs episodes, done where such a process starts (the
command line's simulator verbs, each worker of a study), never on import.

:func:`tune_for_episodes` keeps freed memory in the C allocator, gives numpy small pages and holds
OpenCV to one thread. None of it changes a computed number; each can be turned off through the
environment (``VSL_DEFAULT_MEMORY=1``, ``VSL_DEFAULT_THREADS=1``, or the libraries' own variables).
"""

from __future__ import annotations

import os as _os
import sys as _sys

#: glibc's mallopt parameters, and what this process sets them to (see :func:`_keep_freed_memory`).
_M_TRIM_THRESHOLD, _M_TOP_PAD, _M_MMAP_THRESHOLD, _M_MMAP_MAX = -1, -2, -3, -4
KEEP_FREED = {_M_MMAP_THRESHOLD: 32 << 20, _M_TRIM_THRESHOLD: 1 << 30, _M_TOP_PAD: 16 << 20}


def _keep_freed_memory() -> None:
    """Let the C allocator keep freed memory for the next allocation instead of handing it back to
    the kernel. A frame's buffers (the renderer's, their arrays and every full-image temporary, a
    few MB each) are allocated and freed again for every frame; by default glibc maps each of them
    fresh and unmaps it when freed, and the kernel zeroes every page of it again at the first touch
    (on this machine 5-30 us a page, a fifth of an episode's CPU time went to it). Nothing computed
    changes, only where the memory comes from. Not on other C libraries, nor where the user tuned
    glibc's allocator through its environment variables."""
    if not _sys.platform.startswith("linux"):
        return
    if any(name.startswith("MALLOC_") for name in _os.environ) or "GLIBC_TUNABLES" in _os.environ:
        return
    try:
        import ctypes
        libc = ctypes.CDLL(None)
        if not hasattr(libc, "gnu_get_libc_version"):
            return
        for param, value in KEEP_FREED.items():
            libc.mallopt(param, value)
    except (OSError, AttributeError):
        pass


def _small_pages_for_numpy() -> None:
    """numpy asks the kernel for huge pages for every array of 4 MB or more (a frame's); here each
    such page is zeroed at its first touch, 2 MB at a time, which costs more than the small pages it
    spares. As ``NUMPY_MADVISE_HUGEPAGE=0`` would, unless that variable says otherwise."""
    if "NUMPY_MADVISE_HUGEPAGE" in _os.environ:
        return
    try:
        from numpy._core import multiarray
    except ImportError:  # numpy 1
        try:
            from numpy.core import multiarray
        except ImportError:
            return
    setter = getattr(multiarray, "_set_madvise_hugepage", None)
    if setter is not None:
        setter(False)


def _one_opencv_thread() -> None:
    """OpenCV works on one thread in this process. Its parallel loops (SIFT, warps, remaps, blurs)
    split images of under a megapixel into pieces that cost more CPU to hand between threads than
    they save, and an episode runs beside others (a study's workers, the physics): on this machine
    a Hanoi episode spent about 1 s more CPU with OpenCV's default of a thread per core. The
    results are the same on any number of threads (each piece is computed as it would be alone).
    Not where the user chose OpenCV's threads through its environment variables."""
    if any(name.startswith("OPENCV_FOR_") for name in _os.environ):
        return
    try:
        import cv2
    except ImportError:
        return
    cv2.setNumThreads(1)


def tune_for_episodes() -> None:
    """Tune this process for running episodes (see the module docstring); safe to call again."""
    if _os.environ.get("VSL_DEFAULT_MEMORY") != "1":  # (as the libraries have it: to compare)
        _keep_freed_memory()
        _small_pages_for_numpy()
    if _os.environ.get("VSL_DEFAULT_THREADS") != "1":  # (OpenCV's own threads: to compare)
        _one_opencv_thread()


__all__ = ["KEEP_FREED", "tune_for_episodes"]
