"""Long calls release the GIL and Ctrl-C interrupts them."""

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import armcal

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))

CHILD = textwrap.dedent("""
    import signal, sys, armcal
    # Python installs its Ctrl-C handler only when SIGINT is not ignored, and a job run
    # in the background by a shell without job control inherits SIGINT ignored: install
    # it here, so that the test measures armcal and not how it was started.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    arm = armcal.Arm.from_toml(sys.argv[1])
    print("ready", flush=True)
    try:
        if arm.model == "planar":
            poses = armcal.plan(arm, m=8)["poses"]
            armcal.simulate(arm, poses, errors={"dl": [0, 0, 0, 0], "dq": [0, 0, 0, 0]}, trials=10**8)
        else:
            armcal.plan(arm, m=300, starts=40)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    print("finished", flush=True)
""")


def cpu_seconds(pid):
    """User + system CPU time of a process, from /proc (Linux)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def interrupted(robot, script=CHILD, *args):
    """Runs the child `script` on `robot` and sends SIGINT once it has spent 1.5 s of
    CPU time after saying it is about to call (its start-up takes a fraction of that),
    so the signal lands inside the call: no sleep decides the outcome."""
    child = subprocess.Popen([sys.executable, "-c", script, robot, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "ready"
        start = cpu_seconds(child.pid)
        while cpu_seconds(child.pid) < start + 1.5:
            assert child.poll() is None, child.communicate()
            time.sleep(0.01)
        child.send_signal(signal.SIGINT)
        out, err = child.communicate(timeout=120)
    finally:
        child.kill()
    assert child.returncode == 3, (out, err)
    assert out.strip() == "interrupted", (out, err)


def test_ctrl_c_interrupts_a_long_simulate():
    """10^8 trials (the most armcal runs) would take minutes; Ctrl-C ends them at once."""
    interrupted(os.path.join(ROOT, "examples", "paper-4link.toml"))


def test_ctrl_c_interrupts_a_spatial_design():
    """The UR5's continuous design with 40 starts takes a while; Ctrl-C ends it."""
    interrupted(os.path.join(ROOT, "examples", "ur5.toml"))


def test_two_threads_simulate_concurrently(examples):
    """Both threads run simulate to completion with the GIL released and give the result
    of a single call (their speed is measured by bench/gil.py, not asserted here)."""
    arm = armcal.Arm.from_toml(examples / "paper-4link.toml")
    poses = armcal.plan(arm, m=8)["poses"]
    errors = {"dl": [1.5, -0.6, -0.4, 0.7], "dq": [0.5, -0.5, 0.7, -0.3]}
    single = armcal.simulate(arm, poses, errors=errors, trials=1_000_000, seed=4)
    results = [None, None]
    ticks = []

    def work(i):
        results[i] = armcal.simulate(arm, poses, errors=errors, trials=1_000_000, seed=4)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    # While the workers run without the GIL this thread still runs Python code.
    while any(t.is_alive() for t in threads):
        ticks.append(1)
        threads[0].join(0.001)
    for t in threads:
        t.join()
    # Under a GIL held by the workers this loop could not turn while they compute; 10^6
    # trials keep them busy for tens of milliseconds, hundreds of turns of 1 ms.
    assert len(ticks) >= 5, f"the main thread ran only {len(ticks)} times while the workers computed"
    for r in results:
        assert (r["dl_std"] == single["dl_std"]).all()
        assert (r["dq_std"] == single["dq_std"]).all()


LARGE = textwrap.dedent("""
    import signal, sys, armcal, numpy as np
    signal.signal(signal.SIGINT, signal.default_int_handler)
    arm = armcal.Arm.from_toml(sys.argv[1])
    rng = np.random.default_rng(3)
    poses = rng.uniform(-160.0, 160.0, size=(400_000, 6))
    data = armcal.synth(arm, poses, errors={"d_px_base": 0.4})
    print("ready", flush=True)
    try:
        if sys.argv[2] == "identify":
            armcal.identify(arm, data)
        else:
            armcal.evaluate(arm, poses)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(3)
    print("finished", flush=True)
""")


def interrupted_large(command):
    """`interrupted` for identify or evaluate of 400,000 UR5 poses (many seconds of
    work): they stream the poses a chunk at a time and stop on Ctrl-C."""
    interrupted(os.path.join(ROOT, "examples", "ur5.toml"), LARGE, command)


def test_ctrl_c_interrupts_a_large_identify():
    interrupted_large("identify")


def test_ctrl_c_interrupts_a_large_evaluate():
    interrupted_large("evaluate")
