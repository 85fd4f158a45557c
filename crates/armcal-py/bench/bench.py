"""Speed of the Python package beside the library and the CLI (figures, not tests).

    target/venv/bin/python crates/armcal-py/bench/bench.py
    RAYON_NUM_THREADS=1 target/venv/bin/python crates/armcal-py/bench/bench.py gil

- `identify`: one call on m = 20 (n = 4), against the library's criterion benchmark of
  the same work (`cargo bench -p armcal --bench identification -- commands_identify`).
- `simulate`: 10^4 trials in the call, against `armcal simulate --trials 10000` (run
  the CLI side with hyperfine or farm-bench).
- `gil`: two threads each running `simulate` against one thread; with one rayon thread
  per call, a released GIL lets the two calls share the machine's two cores.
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


def gil():
    call = lambda: armcal.simulate(ARM, POSES20, errors=ERRORS, trials=100_000)  # noqa: E731
    call()
    start = time.perf_counter()
    call()
    one = time.perf_counter() - start
    threads = [threading.Thread(target=call) for _ in range(2)]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    two = time.perf_counter() - start
    print(f"simulate 10^5 trials: one call {one:.3f} s, two calls on two threads {two:.3f} s ({two / one:.2f}× one)")


if __name__ == "__main__":
    what = sys.argv[1:] or ["identify", "simulate"]
    for w in what:
        globals()[w]()
