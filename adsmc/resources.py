"""What this machine gives a process: the cores it may run on and the memory available,
and the refusal of work that needs more than that before it starts."""

from __future__ import annotations

import os

from .errors import ResourceError

__all__ = ["available_memory", "check_fits", "cores"]


def cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS and Windows: no affinity
        return os.cpu_count() or 1


def available_memory() -> int:
    """Bytes of memory available to new allocations without swapping (Linux's
    ``MemAvailable``; elsewhere the free physical pages)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def _size(count: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if count >= scale:
            return f"{count / scale:.3g} {unit}"
    return f"{count:.0f} B"


def check_fits(needed: float, what: str, remedy: str) -> None:
    """Refuse work that will hold ``needed`` bytes (a float: it may be astronomically
    large) when the machine has less available.

    Raises
    ------
    ResourceError
        "<what> would need <size>, more than the <size> available; <remedy>".
    """
    available = available_memory()
    if needed > available:
        raise ResourceError(f"{what} would need {_size(needed)} of memory, more than the {_size(available)} "
                            f"this machine has available; {remedy}")
