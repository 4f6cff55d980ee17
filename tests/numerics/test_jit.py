"""The kernel registry and its compiled-code cache (numerics/jit.py)."""

import subprocess
import sys

import pytest


@pytest.mark.numba
def test_kernels_of_a_module_imported_after_the_first_compile_are_registered():
    """The package imports lazily: a module's kernels may be recorded after the first
    compilation registered the others; they are registered when the next one compiles."""
    code = """
import numpy as np
from coursekeeper.numerics import jit
jit.register_kernels()  # as the first compile does
from coursekeeper.engine.truth_loop import simulate_truth  # records its kernels now
from coursekeeper.autopilots.ndo import AsmcNdoAutopilot
from coursekeeper.ship.truth import FourDofVessel
truth = FourDofVessel()
res = simulate_truth(truth, AsmcNdoAutopilot(truth.vessel.steering_model()), duration=1.0,
                     engine="numba", setpoint=0.1)
print(res.info["engine"], bool(np.isfinite(res.psi[-1])))
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["numba", "True"]


def test_cache_fingerprint_does_not_depend_on_what_was_imported():
    code = ("from coursekeeper.numerics import jit; {imports}"
            "print(sorted(jit._package_kernel_sources()))")
    outs = [subprocess.run([sys.executable, "-c", code.format(imports=i)], capture_output=True,
                           text=True, check=True).stdout
            for i in ("", "import coursekeeper.engine.truth_loop; ")]
    assert outs[0] == outs[1] and "truth_loop.py" in outs[0] and "batch.py" in outs[0]


@pytest.mark.numba
def test_compile_notices_name_the_autopilot_of_each_loop():
    import numba

    from coursekeeper.engine import batch
    from coursekeeper.numerics import jit

    class Dispatcher:
        py_func = batch._lane_loop

    data = {"dispatcher": Dispatcher, "args": (numba.types.literal(3),)}
    assert jit._label(data) == "batch._lane_loop[ASMC+NDO]"
    data["args"] = (numba.types.literal(99),)
    assert jit._label(data) == "batch._lane_loop[kind 99]"


_WORKER = """
import sys, time
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from coursekeeper.numerics import jit
import slow_kernel
fn = jit.njit(slow_kernel.many_branches)
here = Path(sys.argv[1])
(here / f"ready-{sys.argv[2]}").touch()
while len(list(here.glob("ready-*"))) < 2:  # both processes reach the first call together
    time.sleep(0.005)
assert fn(3.0) == slow_kernel.many_branches(3.0)
print(len(jit.compile_times()))
"""


@pytest.mark.numba
def test_two_processes_sharing_the_cache_compile_an_entry_point_once(tmp_path):
    """Started together on a cold cache, one process compiles, the other waits for its
    lock and loads what it saved (without the lock both compile)."""
    import os

    lines = "\n".join(f"    if x > {k}.5:\n        y += x * {k}.25 - y / {k + 1}.0"
                      for k in range(40))
    (tmp_path / "slow_kernel.py").write_text(f"def many_branches(x):\n    y = 0.0\n{lines}\n"
                                             "    return y\n")
    env = {**os.environ, "COURSEKEEPER_CACHE_DIR": str(tmp_path / "cache")}
    procs = [subprocess.Popen([sys.executable, "-c", _WORKER, str(tmp_path), str(i)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for i in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1][-2000:] for o in outs]
    assert sorted(int(o[0]) for o in outs) == [0, 1]
