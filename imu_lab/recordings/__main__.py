"""``python -m imu_lab.recordings simulate --seed 1 --out data/sim_course.npz``: write the simulated course session."""

import sys

from .simulate import main

USAGE = "usage: python -m imu_lab.recordings simulate [--seed N] [--fs HZ] [--out FILE]"

if __name__ == "__main__":
    if sys.argv[1:2] != ["simulate"]:
        sys.exit(USAGE)
    main(sys.argv[2:])
