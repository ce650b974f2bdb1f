"""``python -m imu_lab.recordings simulate --seed 1 --out data/sim_course.npz``: write the simulated course session.

``python -m imu_lab.recordings fake-phone --port 8080``: serve a recording as phyphox's remote access would
(:mod:`imu_lab.recordings.fake_phone`), for demonstrating the live source without a phone.
"""

import sys

from .simulate import main

USAGE = ("usage: python -m imu_lab.recordings simulate [--seed N] [--fs HZ] [--out FILE]\n"
         "       python -m imu_lab.recordings fake-phone [--port 8080] [--recording FILE] [--speed 1] [--minutes 60]")

if __name__ == "__main__":
    if sys.argv[1:2] == ["fake-phone"]:
        from .fake_phone import main as fake_phone

        fake_phone(sys.argv[2:])
    elif sys.argv[1:2] != ["simulate"]:
        sys.exit(USAGE)
    else:
        main(sys.argv[2:])
