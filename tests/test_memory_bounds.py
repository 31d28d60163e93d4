"""The memory a process may use is bounded by the least of the machine's available memory,
its own address-space and data-segment limits and its memory cgroup's limit; work that
needs more is refused before it starts, a Pinocchio model whose Data cannot fit included.

(Issue: under ``prlimit --as`` a long run died with numpy's MemoryError instead of being
refused, the bound read only MemAvailable; a 1000-joint chain made ``model.createData()``
grow past 20 GB until the OOM killer ended the process without a word.)

The limits are set on subprocesses, each from the size a probe of the same imports
reaches, so that no test depends on how large this machine makes a Python process.
"""

import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pinocchio as pin
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from adsmc.resources import PROC, available_memory, check_model_fits, memory_bounds, model_data_bytes

PRLIMIT = shutil.which("prlimit")
needs_prlimit = pytest.mark.skipif(PRLIMIT is None or not Path("/proc/self/status").exists(),
                                   reason="needs prlimit (util-linux) and /proc")
needs_proc = pytest.mark.skipif(not Path("/proc/self/statm").exists(), reason="needs /proc")
AS_LIMIT = "the process's address-space limit (ulimit -v / prlimit --as) leaves"
DATA_LIMIT = "the process's data-segment limit (ulimit -d / prlimit --data) leaves"
MACHINE = "this machine has available"

VMSIZE = "next(int(line.split()[1]) * 1024 for line in open('/proc/self/status') if line.startswith('VmSize:'))"
#: what the run test's child imports and builds before it simulates
RUN_SETUP = """
import time
import adsmc
robot = adsmc.load_robot("paper_2dof")
controller, reference = adsmc.ADSMC(robot), adsmc.Sinusoid(robot.home, 0.3, 0.5, robot=robot)
"""
#: what the model tests' child imports and builds before it checks
MODEL_SETUP = """
import pinocchio as pin
from adsmc.resources import check_model_fits, model_data_bytes
from test_memory_bounds import chain_urdf
chain = pin.buildModelFromXML(chain_urdf(1000))
arm = pin.buildModelFromXML(chain_urdf(6))
"""


def chain_urdf(joints: int) -> str:
    """A URDF of a serial chain of ``joints`` revolute joints, each link 1 kg."""
    links = ['<link name="base"/>']
    for i in range(joints):
        links.append(f'<link name="link{i}"><inertial><origin xyz="0 0 0.05"/><mass value="1"/>'
                     '<inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>'
                     f'<joint name="joint{i}" type="revolute"><parent link="{"base" if i == 0 else f"link{i - 1}"}"/>'
                     f'<child link="link{i}"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>'
                     '<limit lower="-3" upper="3" effort="10" velocity="10"/></joint>')
    return f'<robot name="chain{joints}">{"".join(links)}</robot>'


def python(code: str, *limits: str) -> subprocess.CompletedProcess:
    """``code`` run by this Python in a subprocess under ``prlimit`` ``limits``
    (``--as=...``), with this folder importable."""
    command = [PRLIMIT, *limits] if limits else []
    return subprocess.run([*command, sys.executable, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                          timeout=120, cwd=Path(__file__).parent)


def size_after(setup: str) -> int:
    """The virtual size [B] a subprocess reaches after ``setup``."""
    probe = python(setup + f"\nprint({VMSIZE})")
    assert probe.returncode == 0, probe.stderr
    return int(probe.stdout)


# -- the bounds of a limited process --------------------------------------------------------------


@pytest.mark.slow
@needs_prlimit
def test_available_memory_is_at_most_what_the_address_space_and_data_limits_leave():
    limit = size_after("import adsmc.resources") + 300_000_000
    result = python(f"""
        from adsmc.resources import available_memory, memory_bounds
        before = {VMSIZE}
        available, bounds = available_memory(), memory_bounds()
        after = {VMSIZE}
        print(before, available, after)
        print(*(bound for _, bound in bounds), sep="\\n")
        """, f"--as={limit}", f"--data={limit}")
    assert result.returncode == 0, result.stderr
    numbers, *bounds = result.stdout.splitlines()
    before, available, after = map(int, numbers.split())
    assert limit - after <= available <= limit - before
    assert bounds[:3] == [MACHINE, AS_LIMIT, DATA_LIMIT]


@pytest.mark.slow
@needs_prlimit
def test_a_run_that_cannot_fit_under_the_address_space_limit_is_refused_at_once():
    needed = 8 * 10_000_001 * (2 + 2 * 2 + 7 * 2)  # 10^4 s of paper_2dof at dt = 1 ms: 1.6 GB (loop.bytes_per_sample)
    if available_memory() < 2 * needed:
        pytest.skip("the machine itself has too little memory to show the address-space limit")
    limit = size_after(RUN_SETUP) + 150_000_000
    result = python(RUN_SETUP + """
start = time.monotonic()
try:
    adsmc.simulate(robot, controller, reference, 10000.0)
except adsmc.ResourceError as refused:
    print(f"{time.monotonic() - start:.3f}", refused, sep="\\n")
""", f"--as={limit}")
    assert result.returncode == 0 and result.stderr == "", result.stderr  # no traceback: refused, nothing else
    seconds, message = result.stdout.splitlines()
    assert float(seconds) < 5.0
    assert message.startswith("recording 1e+07 samples of the run would need 1.6 GB of memory, more than the ")
    assert message.endswith(f"{AS_LIMIT}; shorten the duration or raise dt or record_every")


@pytest.mark.slow
@needs_prlimit
def test_a_model_whose_data_cannot_fit_is_refused_before_any_is_built_and_an_arm_is_not():
    limit = size_after(MODEL_SETUP) + 300_000_000
    result = python(MODEL_SETUP + f"""
before = {VMSIZE}
try:
    check_model_fits(chain, "the Data of a 1000-joint chain")
except MemoryError as refused:
    print(type(refused).__name__, refused, sep="\\n")
print({VMSIZE} - before)
check_model_fits(arm, "the Data of a 6-joint arm")
data = arm.createData()
print(model_data_bytes(arm))
""", f"--as={limit}")
    assert result.returncode == 0, result.stderr
    error, message, growth, arm_bytes = result.stdout.splitlines()
    assert error == "ResourceError"
    assert message.startswith("the Data of a 1000-joint chain would need 32.3 GB of memory, more than the ")
    assert message.endswith(f"{AS_LIMIT}; lock joints (locked_joints=...) or use a smaller model")
    assert int(growth) < 10_000_000  # refused from the model's sizes: nothing was allocated for it
    assert float(arm_bytes) < 1e6


@pytest.mark.slow
@needs_prlimit
def test_loading_a_robot_whose_data_cannot_fit_is_refused_in_one_line(tmp_path):
    (tmp_path / "chain.urdf").write_text(chain_urdf(1000))
    setup = "import adsmc\n"
    limit = size_after(setup) + 600_000_000
    result = python(setup + f"""
try:
    adsmc.load_robot({str(tmp_path / "chain.urdf")!r})
except adsmc.ResourceError as refused:
    print(refused)
""", f"--as={limit}")
    assert result.returncode == 0 and result.stderr == "", result.stderr
    assert result.stdout.startswith("the dynamics of chain (1000 joints) would need 32.3 GB of memory, more than the ")


def test_the_estimate_of_a_6_joint_arm_is_small_and_it_fits(ur5):
    assert ur5.model.njoints == 7 and model_data_bytes(ur5.model) < 1e6
    check_model_fits(ur5.model, "the Data of UR5")


def test_a_1000_joint_chain_is_estimated_past_32_gb_by_its_four_nv_cubed_tensors():
    assert 32e9 < model_data_bytes(pin.buildModelFromXML(chain_urdf(1000))) < 32.5e9


@pytest.mark.slow
@needs_proc
def test_the_estimate_bounds_a_measured_data_closely():
    """In a fresh process, the data segment (/proc/self/statm) grows by at most the
    estimate, and by no less than 95 % of it, when a 150-joint chain's Data is built, and
    ``createData()``'s peak resident growth is at most twice it."""
    result = python("""
        import os
        import pinocchio as pin
        from adsmc.resources import model_data_bytes
        from test_memory_bounds import chain_urdf

        def data_segment():
            with open("/proc/self/statm") as statm:
                return int(statm.read().split()[5]) * os.sysconf("SC_PAGE_SIZE")

        def status(key):
            return next(int(line.split()[1]) * 1024 for line in open("/proc/self/status") if line.startswith(key))

        model = pin.buildModelFromXML(chain_urdf(150))
        before = data_segment()
        data = pin.Data(model)
        grown = data_segment() - before
        del data
        resident = status("VmRSS:")
        data = model.createData()
        print(model_data_bytes(model), grown, status("VmHWM:") - resident)
        """)
    assert result.returncode == 0, result.stderr
    estimate, grown, peak = map(float, result.stdout.split())
    assert 0.95 * estimate <= grown <= estimate
    assert peak <= 2 * estimate


# -- reading /proc and the cgroup files ---------------------------------------------------------------


def fake_proc(root: Path, **files: str) -> Path:
    """A /proc under ``root`` holding ``files`` (``meminfo``, ``self/status``, ...: keys
    with ``__`` for ``/``), any undecodable bytes (surrogate escapes) as they are."""
    proc = root / "proc"
    (proc / "self").mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (proc / name.replace("__", "/")).write_bytes(text.encode("utf-8", "surrogateescape"))
    return proc


def write(directory: Path, **files: str) -> None:
    """``files`` in ``directory`` (keys with ``_`` for the first ``.``: ``memory_max``),
    any undecodable bytes (surrogate escapes) as they are."""
    directory.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (directory / name.replace("_", ".", 1)).write_bytes(text.encode("utf-8", "surrogateescape"))


def mount(point: Path, kind: str, root: str = "/") -> str:
    """A mountinfo line of a cgroup hierarchy (``kind`` "cgroup2" or "cgroup" for v1's
    memory) mounted at ``point``, its spaces escaped as the kernel does."""
    options = "rw,nsdelegate" if kind == "cgroup2" else "rw,memory"
    return f"42 32 0:39 {root} {str(point).replace(' ', chr(92) + '040')} rw,relatime shared:9 - {kind} cgroup {options}\n"


def test_memavailable_is_read_in_bytes_and_without_it_the_free_pages_are(tmp_path):
    proc = fake_proc(tmp_path, meminfo="MemTotal:  2000 kB\nMemFree:  100 kB\nMemAvailable:    1500 kB\n")
    assert memory_bounds(proc) == [(1536000, MACHINE)]
    for text in ("MemAvailable: lots kB\n", "MemAvailable:\n", "MemAvailable: -5 kB\n", "MemFree: 100 kB\n"):
        proc = fake_proc(tmp_path, meminfo=text)
        (available, bound), = memory_bounds(proc)
        assert available > 0 and bound == MACHINE
    (tmp_path / "proc" / "meminfo").unlink()
    (available, bound), = memory_bounds(proc)
    assert available > 0 and bound == MACHINE


def test_without_a_limit_neither_vmsize_nor_vmdata_bounds_anything(tmp_path):
    proc = fake_proc(tmp_path, meminfo="MemAvailable: 1000 kB\n", self__status="VmSize:\t 100 kB\nVmData:\t 50 kB\n")
    assert memory_bounds(proc) == [(1024000, MACHINE)]  # pytest runs with no address-space limit


@pytest.mark.slow
@needs_prlimit
def test_the_limits_less_vmsize_and_vmdata_and_a_malformed_or_missing_status_leaves_them_out(tmp_path):
    cases = {"both": "Name:\tpython\nVmPeak:\t 9999 kB\nVmSize:\t   1000 kB\nVmData:\t 500 kB\n",
             "over": "VmSize: 5000000 kB\nVmData: x kB\n",
             "garbled": "VmSize 1000 kB\nVmData:\n\0\n",
             "missing": None}
    for name, text in cases.items():
        proc = fake_proc(tmp_path / name, meminfo="MemAvailable: 9000000 kB\n")
        if text is not None:
            (proc / "self" / "status").write_text(text)
    result = python(f"""
        from pathlib import Path
        from adsmc.resources import memory_bounds
        for name in {list(cases)!r}:
            print(name, memory_bounds(Path({str(tmp_path)!r}) / name / "proc")[1:])
        """, "--as=4000000000", "--data=3000000000")
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == [
        f"both {[(4000000000 - 1024000, AS_LIMIT), (3000000000 - 512000, DATA_LIMIT)]}",
        f"over {[(0, AS_LIMIT)]}",
        "garbled []",
        "missing []",
    ]


def test_a_cgroup_v2_limit_less_its_usage_bounds_the_memory_and_its_page_cache_counts_as_free(tmp_path):
    hierarchy = tmp_path / "sys fs" / "cgroup"  # a space, escaped in mountinfo
    proc = fake_proc(tmp_path, meminfo="MemAvailable: 9000000 kB\n", self__cgroup="0::/user.slice/app.scope\n",
                     self__mountinfo="22 1 8:1 / / rw - ext4 /dev/sda1 rw\n" + mount(hierarchy, "cgroup2"))
    write(hierarchy, memory_current="123\n")  # the root has no memory.max
    write(hierarchy / "user.slice", memory_max="3000000000\n", memory_current="2500000000\n",
          memory_stat="anon 1000\nactive_file 10\ninactive_file 400000000\n")
    write(hierarchy / "user.slice" / "app.scope", memory_max="max\n", memory_current="2000000000\n")
    assert memory_bounds(proc)[1:] == [
        (900000000, f"the memory limit of cgroup {hierarchy / 'user.slice'} (memory.max) leaves")]
    write(hierarchy / "user.slice" / "app.scope", memory_max="1500000000\n")
    assert [left for left, _ in memory_bounds(proc)] == [9216000000, 0, 900000000]  # usage over the limit: nothing left
    assert min(memory_bounds(proc))[1] == f"the memory limit of cgroup {hierarchy / 'user.slice' / 'app.scope'} (memory.max) leaves"


def test_a_cgroup_v1_memory_limit_is_read_and_its_unlimited_is_none(tmp_path):
    hierarchy = tmp_path / "cgroup" / "memory"
    proc = fake_proc(tmp_path, meminfo="MemAvailable: 9000000 kB\n",
                     self__cgroup="9:name=systemd:/\n5:cpu,cpuacct:/job\n4:memory:/process_api/job\n0::/\n",
                     self__mountinfo=mount(tmp_path / "cgroup" / "cpu", "cgroup").replace("memory", "cpu")
                     + mount(hierarchy, "cgroup"))
    write(hierarchy, memory_limit_in_bytes="9223372036854771712\n", memory_usage_in_bytes="5000000000\n")
    write(hierarchy / "process_api", memory_limit_in_bytes="2000000000\n", memory_usage_in_bytes="1500000000\n",
          memory_stat="cache 600000000\ninactive_file 1\ntotal_inactive_file 500000000\n")
    write(hierarchy / "process_api" / "job", memory_limit_in_bytes="9223372036854771712\n",
          memory_usage_in_bytes="1400000000\n")
    assert memory_bounds(proc)[1:] == [
        (1000000000, f"the memory limit of cgroup {hierarchy / 'process_api'} (memory.limit_in_bytes) leaves")]


def test_a_cgroup_mounted_from_within_its_hierarchy_is_read_at_the_mount(tmp_path):
    """A container sees its own cgroup mounted (mountinfo's root) at the hierarchy's mount
    point; a path outside the mounted root is read at the mount point too."""
    hierarchy = tmp_path / "cgroup"
    write(hierarchy, memory_max="1000000\n", memory_current="250000\n")
    for path in ("/docker/abc", "/docker/abc/", "/docker", "/other/../docker/abc"):
        proc = fake_proc(tmp_path, meminfo="MemAvailable: 9000000 kB\n", self__cgroup=f"0::{path}\n",
                         self__mountinfo=mount(hierarchy, "cgroup2", root="/docker/abc"))
        assert memory_bounds(proc)[1:] == [(750000, f"the memory limit of cgroup {hierarchy} (memory.max) leaves")]


@pytest.mark.parametrize("files", [
    {},  # no cgroup files at all
    {"self__cgroup": "0::/app\n"},  # no mountinfo
    {"self__mountinfo": "garbage\n - \n1 2 3\n"},  # no cgroup file
    {"self__cgroup": "0::app\nnonsense\n::\n0::/\0\n", "self__mountinfo": "42 32 0:39 / {point} rw - cgroup2 cgroup2 rw\n"},
    {"self__cgroup": "0::/app\n", "self__mountinfo": "42 32 0:39 / {point} rw - ext4 cgroup2 rw\n"},
])
def test_missing_or_malformed_cgroup_files_leave_the_cgroup_bound_out(tmp_path, files):
    point = tmp_path / "cgroup"
    write(point / "app", memory_max="1000\n", memory_current="10\n")
    proc = fake_proc(tmp_path, meminfo="MemAvailable: 9000000 kB\n",
                     **{name: text.format(point=point) for name, text in files.items()})
    assert memory_bounds(proc) == [(9216000000, MACHINE)]


@pytest.mark.parametrize("limit, usage, stat", [
    ("12abc\n", "10\n", ""), ("-5\n", "10\n", ""), ("1000\n", "", ""), ("1000\n", "ten\n", ""), ("", "", ""),
    ("1e9\n", "10\n", ""), ("max\n", "10\n", ""),
])
def test_malformed_cgroup_numbers_leave_that_cgroup_out(tmp_path, limit, usage, stat):
    point = tmp_path / "cgroup"
    write(point / "app", memory_max=limit, memory_current=usage, memory_stat=stat)
    proc = fake_proc(tmp_path, meminfo="MemAvailable: 9000000 kB\n", self__cgroup="0::/app\n",
                     self__mountinfo=mount(point, "cgroup2"))
    assert memory_bounds(proc) == [(9216000000, MACHINE)]


def test_a_malformed_memory_stat_counts_no_page_cache_as_free(tmp_path):
    point = tmp_path / "cgroup"
    write(point / "app", memory_max="1000\n", memory_current="300\n", memory_stat="inactive_file lots\n")
    proc = fake_proc(tmp_path, meminfo="MemAvailable: 9000000 kB\n", self__cgroup="0::/app\n",
                     self__mountinfo=mount(point, "cgroup2"))
    assert memory_bounds(proc)[1:] == [(700, f"the memory limit of cgroup {point / 'app'} (memory.max) leaves")]


def test_the_real_proc_gives_the_machine_first_and_memory_available():
    bounds = memory_bounds(PROC)
    assert bounds[0][1] == MACHINE and all(isinstance(left, int) and left >= 0 for left, _ in bounds)
    assert available_memory() > 0


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("proc")


KERNEL_WORDS = st.sampled_from(["MemAvailable:", "VmSize:", "VmData:", "kB", "0::", "4:memory:", "/", " - ", "cgroup2",
                                "cgroup", "rw,memory", "max", "inactive_file", "\\040", "\n", " ", "\t", ":", "0",
                                "9223372036854771712", "-1", "\0", "\udcff"])
TEXT = st.lists(st.one_of(KERNEL_WORDS, st.text(max_size=8), st.integers(0, 2**70).map(str)), max_size=40).map("".join)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(meminfo=TEXT, status=TEXT, cgroup=TEXT, memory_max=TEXT, memory_current=TEXT, memory_stat=TEXT)
def test_any_file_contents_give_bounds_and_never_an_error(scratch, meminfo, status, cgroup, memory_max,
                                                          memory_current, memory_stat):
    point = scratch / "cgroup"
    files = {"meminfo": meminfo, "self__status": status, "self__cgroup": cgroup,
             "self__mountinfo": mount(point, "cgroup2") + cgroup}
    proc = fake_proc(scratch, **files)
    write(point, memory_max=memory_max, memory_current=memory_current, memory_stat=memory_stat)
    bounds = memory_bounds(proc)
    assert bounds[0][1] == MACHINE
    assert all(isinstance(left, int) and left >= 0 and isinstance(bound, str) for left, bound in bounds)
