"""Speed of the Python package beside the library and the CLI (figures, not tests).

    target/venv/bin/python crates/armcal-py/bench/bench.py
    RAYON_NUM_THREADS=1 target/venv/bin/python crates/armcal-py/bench/bench.py gil

- `identify`: one call on m = 20 (n = 4), against the library's criterion benchmark of
  the same work (`cargo bench -p armcal --bench identification -- commands_identify`).
- `simulate`: 10^4 trials in the call, against `armcal simulate --trials 10000` (run
  the CLI side with hyperfine or farm-bench).
- `gil` (run with RAYON_NUM_THREADS=1): `simulate` on one thread beside pure-Python work
  on another; with the GIL released the pair takes about the longer of the two.
"""

import pathlib
import sys
import threading
import time
import timeit

import armcal

ROOT = pathlib.Path(__file__).resolve().parents[3]
ARM = armcal.Arm.from_toml(ROOT / "examples" / "paper-4link.toml")
ERRORS = {"dl": [1.5, -0.6, -0.4, 0.7], "dq": [0.5, -0.5, 0.7, -0.3]}
POSES20 = armcal.plan(ARM, m=20, certificate=False)["poses"]


def best(fn, number, repeat=7):
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def identify():
    meas = armcal.synth(ARM, POSES20, errors=ERRORS, seed=7)
    t = best(lambda: armcal.identify(ARM, meas), number=2000)
    print(f"identify, n = 4, m = 20: {t * 1e6:.2f} µs per call")


def simulate():
    t = best(lambda: armcal.simulate(ARM, POSES20, errors=ERRORS, trials=10_000), number=5)
    print(f"simulate, 10^4 trials, m = 20: {t * 1e3:.2f} ms per call")


def python_work():
    """Pure-Python work that needs the GIL throughout."""
    x = 0
    for i in range(3_000_000):
        x += i * i
    return x


def gil():
    """simulate on one rayon thread beside pure-Python work on another Python thread.
    Each needs one core; if simulate released the GIL the pair takes about the longer of
    the two, if it held it, about their sum. (Two simulate calls cannot show this on
    two cores: one call's rayon pool already uses both.)"""
    sim = lambda: armcal.simulate(ARM, POSES20, errors=ERRORS, trials=300_000)  # noqa: E731

    def timed(fn):
        start = time.perf_counter()
        fn()
        return time.perf_counter() - start

    sim()
    t_sim, t_py = timed(sim), timed(python_work)

    def both():
        t = threading.Thread(target=sim)
        t.start()
        python_work()
        t.join()

    t_both = timed(both)
    print(
        f"simulate {t_sim:.3f} s, Python loop {t_py:.3f} s, both at once {t_both:.3f} s "
        f"({t_both / max(t_sim, t_py):.2f}× the longer, {t_both / (t_sim + t_py):.2f}× the sum)"
    )


if __name__ == "__main__":
    what = sys.argv[1:] or ["identify", "simulate"]
    for w in what:
        globals()[w]()
