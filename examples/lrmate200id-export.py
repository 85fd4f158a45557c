#!/usr/bin/env python3
"""Write armcal synth's measurements as a laser tracker exports them.

    python3 examples/lrmate200id-export.py MEASUREMENTS.csv > EXPORT.txt

The export has no header and is space separated. Each line holds the three
reflectors' X Y Z (mm), then six columns the tracker software adds (time, air
temperature, pressure, humidity, the reflector count and a status word), then the
controller's readings J1..J6 in degrees, as the robot program logged them (J3
relative to J2 on a FANUC, which the robot file's [[coupling]] maps). Only the
standard library is used.
"""

import csv
import sys


def main() -> None:
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    with open(sys.argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    out = sys.stdout
    for i, r in enumerate(rows):
        # The tracker writes 4 decimals (0.1 µm); the controller logs 4 (0.0001°).
        xyz = [f"{float(r[f'{a}{k}']):.4f}" for k in (1, 2, 3) for a in "xyz"]
        extra = [f"{10.0 + 2.5 * i:.1f}", "21.4", "1013.2", "38", "3", "0x00"]
        joints = [f"{float(r[f'q{j}']):.4f}" for j in range(1, 7)]
        out.write(" ".join(xyz + extra + joints) + "\n")


if __name__ == "__main__":
    main()
