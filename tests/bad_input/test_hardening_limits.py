"""Nothing a user passes takes the process down.

Sizes from duration/dt are bounded by one step limit (a ValueError), an
allocation under it that does not fit is a MemoryError, and Ctrl-C stops a
long run with a KeyboardInterrupt that keeps the samples recorded so far.
The process-level cases run in a child interpreter, so that an abort, a
memory limit or a signal cannot touch the test runner.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

import ddmr
from ddmr._args import MAX_STEPS
from ddmr.experiments.batch import Run, run_batch

REF = ddmr.trajectories.figure_eight(period=45.0)
GAINS = ddmr.Gains.pole_placement(0.6, 2.0)
BURGER = ddmr.Robot.turtlebot3_burger()

#: Generous: only there so that a hung child fails the test instead of
#: hanging the suite. Nothing asserts how long anything took.
DEADLINE_S = 300


def child(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=DEADLINE_S,
    )


@pytest.mark.parametrize(
    "kw", [{"duration": 1e12}, {"dt": 1e-15}, {"duration": 1e300, "dt": 1e-300}]
)
def test_simulate_refuses_more_steps_than_the_limit(kw):
    args = {"duration": 10.0, "dt": 0.01, **kw}
    with pytest.raises(ValueError, match=r"^duration/dt must give between 1 and 50000000 steps"):
        ddmr.simulate(REF, GAINS, **args)


@pytest.mark.parametrize("kw", [{"duration": 1e12}, {"dt": 1e-15}])
def test_run_batch_refuses_more_steps_than_the_limit(kw):
    args = {"duration": 10.0, "dt": 0.01, **kw}
    with pytest.raises(ValueError, match=r"^duration/dt .*MAX_STEPS"):
        run_batch([Run(REF, GAINS, BURGER, (1.1, 0.8, 0.0))], **args)


@pytest.mark.parametrize("kw", [{"duration": 1e12}, {"dt": 1e-15}])
def test_the_numpy_reference_shares_the_limit(kw):
    from ddmr import reference

    args = {"duration": 10.0, "dt": 0.01, **kw}
    with pytest.raises(ValueError, match=r"^duration/dt .*MAX_STEPS"):
        reference.simulate(REF, GAINS, **args)


def test_the_limit_itself_is_accepted_and_one_more_is_not():
    from ddmr._args import step_count

    assert step_count(MAX_STEPS * 0.01, 0.01)[2] == MAX_STEPS
    with pytest.raises(ValueError, match="duration/dt"):
        step_count((MAX_STEPS + 1) * 0.01, 0.01)


@pytest.mark.parametrize("command", ["sweep", "compare"])
@pytest.mark.parametrize("flags", [["--duration", "1e12"], ["--dt", "1e-15"]])
def test_cli_refuses_a_huge_run_instead_of_aborting(command, flags):
    # How the CLI words an error (one line, status 2) is cli.py's business;
    # here: the run is refused by the step limit before any allocation, so
    # the process ends on the ValueError, not on SIGABRT.
    out = subprocess.run(
        [sys.executable, "-m", "ddmr", command, "--no-progress", *flags],
        capture_output=True,
        text=True,
        timeout=DEADLINE_S,
    )
    assert out.returncode > 0, out.stderr
    assert "duration/dt must give between 1 and 50000000 steps" in out.stderr
    assert "memory allocation" not in out.stderr


def test_an_allocation_that_does_not_fit_is_a_memory_error():
    # 40 million steps is under the step limit; their float64 arrays need
    # about 5.5 GB, far beyond an address space capped at 2 GiB.
    out = child(
        """
        import resource
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))
        import ddmr
        ref = ddmr.trajectories.figure_eight(period=45.0)
        try:
            ddmr.simulate(ref, ddmr.Gains.pole_placement(0.6, 2.0), duration=4e5, dt=0.01)
        except MemoryError as e:
            print("MemoryError", e)
        # The interpreter is still usable afterwards.
        print(len(ddmr.simulate(ref, ddmr.Gains.pole_placement(0.6, 2.0), duration=1.0)))
        """
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("MemoryError cannot allocate"), out.stdout
    assert lines[1] == "101"


def test_batch_scratch_memory_that_does_not_fit_is_a_memory_error():
    # Each scoring thread keeps two float64 error signals of every sample:
    # 16 bytes a step, 800 MB at the step limit, beyond a 512 MiB cap.
    out = child(
        """
        import resource
        import ddmr
        from ddmr.experiments.batch import Run, run_batch
        resource.setrlimit(resource.RLIMIT_AS, (512 << 20, 512 << 20))
        ref = ddmr.trajectories.figure_eight(period=45.0)
        run = Run(ref, ddmr.Gains.pole_placement(0.6, 2.0), ddmr.Robot.turtlebot3_burger(),
                  (1.1, 0.8, 0.0))
        try:
            run_batch([run], duration=5e5, dt=0.01)
        except MemoryError as e:
            print("MemoryError", e)
        """
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("MemoryError cannot allocate"), out.stdout + out.stderr


# The child waits, from a second thread, until its main thread is inside
# the Rust loop (the GIL is then released and the frame stays on the line
# that calls into _core), and only then raises SIGINT, so that the signal
# meets the loop rather than the Python code around it. Should it still
# land just before the call (a KeyboardInterrupt from Python code), or the
# call end before the thread got to look (a loaded machine can keep it from
# running), the child tries again; a signal raised during the call that did
# not stop it is a failure. The child first restores Python's own SIGINT
# handler and unblocks SIGINT, so that nothing it inherits from the test
# process decides the result.
INTERRUPTER = """
import linecache, signal, sys, threading, time

INHERITED = (signal.getsignal(signal.SIGINT), signal.pthread_sigmask(signal.SIG_BLOCK, []))
signal.signal(signal.SIGINT, signal.default_int_handler)
signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
FIRED = []  # monotonic times at which SIGINT was raised

def raised_during(t0, t1):
    return any(t0 <= t <= t1 for t in FIRED)

def interrupt_inside(func, call):
    main = threading.main_thread().ident

    def inside():
        f = sys._current_frames().get(main)
        return f is not None and f.f_code is func.__code__ and call in linecache.getline(
            f.f_code.co_filename, f.f_lineno)

    done = threading.Event()  # set by the caller once its call is over

    def run():
        while not done.is_set():
            if inside() and (time.sleep(0.05) or inside()) and not done.is_set():
                FIRED.append(time.monotonic())
                signal.raise_signal(signal.SIGINT)
                return
            time.sleep(0.01)

    threading.Thread(target=run, daemon=True).start()
    return done
"""

SIMULATE_CHILD = """
import numpy as np
import ddmr
from ddmr import simulation

ref = ddmr.trajectories.figure_eight(period=45.0)
gains = ddmr.Gains.pole_placement(0.6, 2.0)
kw = dict(q0=(1.1, 0.8, 0.0), dt=0.01, dtype=DTYPE)
for attempt in range(5):
    done = interrupt_inside(simulation.simulate, "_core.simulate(")
    t0 = time.monotonic()
    try:
        ddmr.simulate(ref, gains, duration=2e5, **kw)
        done.set()
        if raised_during(t0, time.monotonic()) or attempt == 4:
            print("finished", raised_during(t0, time.monotonic()), INHERITED)
            break
    except KeyboardInterrupt as e:
        done.set()
        r = getattr(e, "result", None)
        if r is None:
            continue
        # The partial run is the start of the full one, bit for bit.
        again = ddmr.simulate(ref, gains, duration=(len(r) - 1) * 0.01, **kw)
        names = ("t", "q", "e", "wheel")
        same = all(np.array_equal(getattr(r, n), getattr(again, n)) for n in names)
        print(type(e).__name__, len(r), r.t.dtype, same)
        break
"""


@pytest.mark.parametrize("dtype", ["float64", "float32"])
def test_ctrl_c_stops_a_long_simulate_with_its_partial_result(dtype):
    out = child(INTERRUPTER + f"DTYPE = {dtype!r}\n" + SIMULATE_CHILD)
    assert "PanicException" not in out.stderr
    assert out.returncode == 0, out.stderr
    words = out.stdout.split()
    assert words[0] == "KeyboardInterrupt", out.stdout + out.stderr
    # Stopped part-way through the 2e7 + 1 samples asked for.
    assert 1 < int(words[1]) < 20_000_001
    assert words[2] == dtype
    assert words[3] == "True"


def test_ctrl_c_stops_a_long_batch():
    out = child(
        INTERRUPTER
        + """
import ddmr
from ddmr.experiments import batch

ref = ddmr.trajectories.figure_eight(period=45.0)
run = batch.Run(ref, ddmr.Gains.pole_placement(0.6, 2.0), ddmr.Robot.turtlebot3_burger(),
                (1.1, 0.8, 0.0))
for attempt in range(5):
    done = interrupt_inside(batch.run_batch, "_core.simulate_batch(")
    t0 = time.monotonic()
    try:
        batch.run_batch([run] * 4, duration=4e5, dt=0.01)
        done.set()
        if raised_during(t0, time.monotonic()) or attempt == 4:
            print("finished", raised_during(t0, time.monotonic()), INHERITED)
            break
    except KeyboardInterrupt:
        print("KeyboardInterrupt")
        break
"""
    )
    assert "PanicException" not in out.stderr
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "KeyboardInterrupt", out.stdout + out.stderr
