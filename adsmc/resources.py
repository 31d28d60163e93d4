"""What this machine gives a process: the cores it may run on and the memory available,
and the refusal of work that needs more than that before it starts.

The memory available is the least of the bounds that apply to this process
(:func:`memory_bounds`), each read only where it exists and is set; a file that is
missing or malformed leaves its bound out:

- the machine: Linux's ``MemAvailable`` (``/proc/meminfo``), elsewhere the free physical
  pages;
- the address-space limit (``RLIMIT_AS``: ``ulimit -v``, ``prlimit --as``) less the
  process's virtual size (``VmSize`` in ``/proc/self/status``);
- the data-segment limit (``RLIMIT_DATA``: ``ulimit -d``, ``prlimit --data``) less its
  data size (``VmData``);
- the memory cgroup's limit less its usage, for the process's own cgroup
  (``/proc/self/cgroup``, found where ``/proc/self/mountinfo`` says the hierarchy is
  mounted) and each cgroup above it: cgroup v2 ``memory.max`` less ``memory.current``,
  v1 ``memory.limit_in_bytes`` less ``memory.usage_in_bytes``; the page cache the kernel
  reclaims first (``inactive_file`` in ``memory.stat``) counts as free, as in
  ``MemAvailable``.

:func:`check_model_fits` refuses a Pinocchio model whose ``Data`` cannot fit, from
:func:`model_data_bytes`, before any of it is built.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from .errors import ResourceError

try:
    import resource
except ImportError:  # Windows: no resource limits
    resource = None

__all__ = ["PROC", "available_memory", "check_fits", "check_model_fits", "cores", "memory_bounds", "model_data_bytes"]

#: where the kernel's process files are (``meminfo``, ``self/status``, ``self/cgroup``,
#: ``self/mountinfo``)
PROC = Path("/proc")
#: a cgroup v1 limit at least this large [B] is the kernel's "unlimited"
_V1_UNLIMITED = 2**62


def cores() -> int:
    """The cores this process may run on (its CPU affinity where the system has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # macOS and Windows: no affinity
        return os.cpu_count() or 1


def _read(path: Path) -> str | None:
    """The text of ``path``, or None where it cannot be read (missing, a directory, a
    name the system refuses)."""
    try:
        return path.read_text(encoding="ascii", errors="replace")
    except (OSError, ValueError):
        return None


def _integer(text: str | None) -> int | None:
    """``text`` as a non-negative decimal integer (blanks around it allowed), else None."""
    return int(text) if text is not None and re.fullmatch(r"\s*[0-9]+\s*", text) else None


def _field(text: str | None, key: str, scale: int = 1) -> int | None:
    """The integer after ``key`` (``"MemAvailable:"``, ``"inactive_file"``) at the start
    of a line of ``text``, times ``scale``; None where there is none or it is no
    non-negative integer."""
    for line in (text or "").splitlines():
        words = line.split()
        if len(words) >= 2 and words[0] == key:
            value = _integer(words[1])
            return None if value is None else value * scale
    return None


def _machine(proc: Path) -> tuple[int, str]:
    """The machine's available memory: ``MemAvailable``, else the free physical pages."""
    available = _field(_read(proc / "meminfo"), "MemAvailable:", 1024)
    if available is None:
        available = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    return available, "this machine has available"


def _rlimits(proc: Path) -> list[tuple[int, str]]:
    """The address-space and data-segment limits, less what the process holds of each."""
    if resource is None:
        return []
    status, bounds = _read(proc / "self" / "status"), []
    for limit, key, name in ((resource.RLIMIT_AS, "VmSize:", "address-space limit (ulimit -v / prlimit --as)"),
                             (resource.RLIMIT_DATA, "VmData:", "data-segment limit (ulimit -d / prlimit --data)")):
        soft = resource.getrlimit(limit)[0]
        used = _field(status, key, 1024)
        if soft != resource.RLIM_INFINITY and used is not None:
            bounds.append((max(0, soft - used), f"the process's {name} leaves"))
    return bounds


def _unescape(path: str) -> str:
    """A path of ``mountinfo``, its octal escapes (``\\040`` a space) decoded."""
    return re.sub(r"\\([0-7]{3})", lambda match: chr(int(match.group(1), 8)), path)


def _cgroup_dirs(proc: Path) -> list[tuple[Path, Path, tuple[str, str, str]]]:
    """(the process's cgroup directory, its hierarchy's mount point, the names of the
    limit, usage and inactive-page-cache entries) of the cgroup v2 hierarchy and of
    cgroup v1's memory hierarchy, where they are mounted."""
    mounts = {}  # "2" or "1": (root of the hierarchy that is mounted, mount point)
    for line in (_read(proc / "self" / "mountinfo") or "").splitlines():
        mine, _, theirs = line.partition(" - ")
        mine, theirs = mine.split(), theirs.split()
        if len(mine) < 5 or len(theirs) < 3:
            continue
        if theirs[0] == "cgroup2" or (theirs[0] == "cgroup" and "memory" in theirs[2].split(",")):
            mounts.setdefault("2" if theirs[0] == "cgroup2" else "1", (_unescape(mine[3]), Path(_unescape(mine[4]))))
    dirs = []
    for line in (_read(proc / "self" / "cgroup") or "").splitlines():
        hierarchy, controllers, path = (line.split(":", 2) + ["", ""])[:3]
        version = "2" if hierarchy == "0" and controllers == "" else "1" if "memory" in controllers.split(",") else None
        if version not in mounts or not path.startswith("/"):
            continue
        root, mount = mounts.pop(version)
        inside = os.path.relpath(path, root)
        here = mount if inside.split(os.sep)[0] == ".." else mount / inside  # outside the mounted root: its top
        names = (("memory.max", "memory.current", "inactive_file") if version == "2" else
                 ("memory.limit_in_bytes", "memory.usage_in_bytes", "total_inactive_file"))
        dirs.append((here, mount, names))
    return dirs


def _cgroups(proc: Path) -> list[tuple[int, str]]:
    """Limit less usage of each memory cgroup from the process's own up to its
    hierarchy's top, where a limit is set."""
    bounds = []
    for here, mount, (limit_name, usage_name, inactive_name) in _cgroup_dirs(proc):
        for level in (here, *here.parents):
            limit, usage = _integer(_read(level / limit_name)), _integer(_read(level / usage_name))
            # unset: v2 writes "max", v1 a number near 2^63
            if limit is not None and usage is not None and (limit_name == "memory.max" or limit < _V1_UNLIMITED):
                used = max(0, usage - (_field(_read(level / "memory.stat"), inactive_name) or 0))
                bounds.append((max(0, limit - used), f"the memory limit of cgroup {level} ({limit_name}) leaves"))
            if level == mount:
                break
    return bounds


def memory_bounds(proc: Path = PROC) -> list[tuple[int, str]]:
    """Each bound on the memory this process may still allocate (module doc), as (bytes
    left, what leaves them: ``"this machine has available"``, ``"the process's
    address-space limit (ulimit -v / prlimit --as) leaves"``, ...); the machine's first
    and always there. ``proc`` is where the kernel's process files are read."""
    return [_machine(proc), *_rlimits(proc), *_cgroups(proc)]


def available_memory() -> int:
    """Bytes this process may still allocate without swapping or being refused: the least
    of :func:`memory_bounds` (the machine's available memory, the address-space and
    data-segment limits, the memory cgroups')."""
    return min(memory_bounds())[0]


def _size(count: float) -> str:
    for unit, scale in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if count >= scale:
            return f"{count / scale:.3g} {unit}"
    return f"{count:.0f} B"


def check_fits(needed: float, what: str, remedy: str) -> None:
    """Refuse work that will hold ``needed`` bytes (a float: it may be astronomically
    large) when the process has less available (:func:`available_memory`).

    Raises
    ------
    ResourceError
        "<what> would need <size> of memory, more than the <size> <the tightest bound:
        this machine has available, the process's address-space limit (ulimit -v /
        prlimit --as) leaves, ...>; <remedy>".
    """
    available, bound = min(memory_bounds())
    if needed > available:
        raise ResourceError(f"{what} would need {_size(needed)} of memory, more than the {_size(available)} {bound}; "
                            f"{remedy}")


def model_data_bytes(model) -> float:
    """Bytes the ``pinocchio.Data`` of Pinocchio ``model`` will hold, from its sizes alone
    (nothing is built): an upper estimate.

    32 nv^3 + 140 nv^2 + 128 nv njoints + 17 njoints^2 + 1000 nv + 8000 njoints
    + 96 nframes + 550 kB, with nv the larger of ``nv`` and ``nvExtended`` (mimic joints).

    The cubic and quadratic terms are Data's own arrays of doubles (8 B) in Pinocchio 4.1's
    ``data.hxx``: the four nv x nv x nv second-derivative tensors ``d2tau_*``; ten
    nv x nv matrices (``M``, ``Minv``, ``C``, ``U``, ``dtau_dq``, ``dtau_dv``, ``ddq_*``,
    ``sDUiJt``), the 6 nv x nv ``kinematic_hessians`` and ``supports_fromRow``; per joint
    a 6 x nv ``Fcrb`` and 10 nv columns of ``jointTorqueRegressor``; three njoints x
    njoints coupling tables; 96 B per frame (``oMf``). The linear terms and the constant
    were fitted to the heap bytes (glibc's ``mallinfo2``) and the resident growth
    (``/proc/self/statm``) of ``pinocchio.Data(model)`` built in a fresh process, for
    chains of 1 to 400 revolute joints (URDF), 1 to 133 spherical, 1 to 66 free-flyer and
    2 to 200 alternating revolute and spherical joints (nv 1 to 400, up to 2.1 GB). The
    estimate is above every measurement: by 0.06 to 1 % of the resident growth where that
    is over 10 MB, by 0.04 to 0.15 MB where it is less (the constant holds the 0.53 MB of
    code and heap pages the first Data touches). A chain of 1000 revolute joints: 32.3 GB.
    """
    nv = float(max(model.nv, getattr(model, "nvExtended", model.nv)))
    joints, frames = float(model.njoints), float(model.nframes)
    return (32 * nv**3 + 140 * nv**2 + 128 * nv * joints + 17 * joints**2
            + 1000 * nv + 8000 * joints + 96 * frames + 550e3)


def check_model_fits(model, what: str) -> None:
    """Refuse to build the Data of Pinocchio ``model`` (``pinocchio.Data(model)``, which
    builds one in place; ``model.createData()`` would hold two at its peak, its Python
    binding copying the one it builds) when it cannot fit in the memory available, before
    any of it is built.

    Raises
    ------
    ResourceError
        "<what> would need <size> of memory, more than the <size> <bound>; lock joints
        (locked_joints=...) or use a smaller model".
    """
    check_fits(model_data_bytes(model), what, "lock joints (locked_joints=...) or use a smaller model")
