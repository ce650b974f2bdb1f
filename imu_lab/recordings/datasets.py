"""Public recorded data: the BROAD benchmark, fetched, checked and loaded as a Recording.

BROAD (the Berlin Robust Orientation Estimation Assessment Dataset) holds 39 trials of a
real IMU (myon aktos-t) recorded together with an optical motion-capture reference
(OptiTrack, eight Flex13 cameras): rest, slow and fast rotations and translations, and
trials disturbed by tapping, vibration and magnets. Licence CC BY 4.0; when you show or
use the data, credit it as

    D. Laidig, M. Caruso, A. Cereatti, T. Seel. BROAD - A Benchmark for Robust Inertial
    Orientation Estimation. Data 6(7):72, 2021. doi:10.3390/data6070072

Every recording loaded here carries that credit in its ``provenance`` and a short form of it
in its ``name`` (so it is in every figure title that uses ``rec.label``).

Getting a trial
---------------
``load_broad(2)`` (or ``load_broad("02_undisturbed_slow_rotation_B")``) downloads the trial
once into the imu-lab data folder, checks it, and loads it. The data folder is
``$IMU_LAB_DATA`` if that environment variable is set, otherwise the user cache folder
(``~/.cache/imu-lab`` on Linux, ``~/Library/Caches/imu-lab`` on macOS,
``%LOCALAPPDATA%\\imu-lab\\Cache`` on Windows); trials go into its ``broad/`` subfolder.
Files come from ``BROAD_BASE_URL`` (``$IMU_LAB_BROAD_URL`` or the ``base_url=`` argument
replace it, for a mirror).

A file is used only if its git blob hash matches the manifest below::

    sha1( b"blob <length in bytes>\\0" + content )

A download goes to a temporary name in the same folder, is checked, and only then renamed,
so an interrupted or corrupt download never sits in the cache under the trial's name. With
no network, the error says which URL to open and where to save the file.

Frames and conventions
----------------------
BROAD's ``imu_acc`` (m/s^2), ``imu_gyr`` (rad/s) and ``imu_mag`` (uT) are in the sensor frame,
and the accelerometer reads +g on the axis pointing up at rest: the course's body frame as it
is. The reference ``opt_quat`` is a Hamilton quaternion [w, x, y, z] that rotates sensor
vectors into an East-North-Up frame whose heading is aligned with magnetic north,
``v_ENU = q_ENU v_B q_ENU*``. The course's world frame is North-West-Up. The two share the
up axis, and::

    v_NWU = [v_N, v_W, v_U] = [v_ENU,y, -v_ENU,x, v_ENU,z] = Rz(-90 deg) v_ENU

so the reference is converted as::

    q_NWU = q_z(-90 deg) (x) q_ENU,      q_z(-90 deg) = [cos 45 deg, 0, 0, -sin 45 deg]

Checked on trial 02 (undisturbed slow rotation B): the resting accelerometer rotated by
``q_NWU`` gives about [-0.02, -0.03, +9.82] m/s^2 (gravity on +z) and the magnetometer
rotated by ``q_NWU`` gives about [15.4, 0.1, -41.5] uT (the horizontal field points north:
+x, y near 0).

What the recording holds
------------------------
``t = k / sampling_rate`` (BROAD records at 2000/7 = 285.7 Hz); ``acc``, ``gyr``, ``mag`` as in
the file, the magnetometer kept sample-and-hold as recorded (it changes in about 70 % of
rows) with ``mag_rate`` estimated from how often it changes; ``ref_quat`` in NWU with NaN
rows where the cameras lost the body; segments from the ``movement`` column: ``"rest"``
(the stationary part before the movement phase), ``"movement"`` (first to last sample that
BROAD scores errors on) and ``"rest_end"`` (after it); extras ``"ref_pos"`` (marker position,
m, NWU, NaN where lost) and ``"movement"`` (the column as booleans).
"""

from __future__ import annotations

import hashlib
import http.client
import os
import re
import socket
import sys
import tempfile
import threading
import urllib.request
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.io

from ..rotations import quat_multiply
from ..units import UNIT_FACTORS, infer_unit
from ..validate import IMULabError
from .recording import Recording
from .tables import as_path
from .timing import held_rate

#: Where BROAD lives (GitHub repository, branch main).
BROAD_REPO = "https://github.com/dlaidig/broad"
#: The folder of the trials' MATLAB files; a trial is ``BROAD_BASE_URL + name + ".mat"``.
BROAD_BASE_URL = "https://github.com/dlaidig/broad/raw/main/data_mat/"
BROAD_LICENSE = "CC BY 4.0"
BROAD_CITATION = (
    "D. Laidig, M. Caruso, A. Cereatti, T. Seel. BROAD - A Benchmark for Robust Inertial "
    "Orientation Estimation. Data 6(7):72, 2021. doi:10.3390/data6070072"
)
#: The short credit put in every BROAD recording's name (and so in figure titles).
BROAD_CREDIT = "Laidig et al. 2021, CC BY 4.0"

#: Environment variables: the data folder, and a replacement for BROAD_BASE_URL.
ENV_DATA = "IMU_LAB_DATA"
ENV_BROAD_URL = "IMU_LAB_BROAD_URL"

#: The sampling rates (Hz) a trial may have, as the loaders' unit check allows for an IMU.
MIN_RATE, MAX_RATE = 1.0, 20000.0

_Q_ENU_TO_NWU = np.array([np.sqrt(0.5), 0.0, 0.0, -np.sqrt(0.5)])  # q_z(-90 deg)


@dataclass(frozen=True)
class BroadTrial:
    """One entry of the manifest: trial number, name, git blob SHA-1 and size (bytes, or None)."""

    number: int
    name: str
    sha1: str
    size: int | None = None

    def __post_init__(self):
        _plain_name(self.name)
        if self.size is not None and (not isinstance(self.size, (int, np.integer)) or isinstance(self.size, bool)
                                      or self.size <= 0):
            raise IMULabError(f"BroadTrial {self.name!r}: size must be the file's length in bytes (a whole number "
                              f"above 0) or None; got {self.size!r}")

    @property
    def filename(self) -> str:
        return f"{self.name}.mat"


_PLAIN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,199}")


def _plain_name(name) -> str:
    """``name`` if it is a plain file name (letters, digits, ``_ . + -``, no folder, not hidden), else an error."""
    if not (isinstance(name, str) and _PLAIN.fullmatch(name) and ".." not in name):
        raise IMULabError(
            f"a BROAD trial's name must be a plain file name such as '02_undisturbed_slow_rotation_B' (letters, "
            f"digits, _ . + -; no folders, no '..'), since the file is saved under it in the cache folder; got "
            f"{name!r}"
        )
    return name


# The manifest: (git blob sha1, size in bytes or None where not known, trial name).
_MANIFEST = """
0ec0ee5d7d517dcee07e10f02b3a9805c3560856 3865812 01_undisturbed_slow_rotation_A
8122841e628f6ab17301e5f0ba33d0b1766bfa8f 3634345 02_undisturbed_slow_rotation_B
3bfb492a716e50b86b9b33559bac7c20a17da7f6 3840316 03_undisturbed_slow_rotation_C
a3406b080e07299a0a34f96b1b471f42272af8c8 4077784 04_undisturbed_slow_rotation_with_breaks_A
003deb49928df1c08828a50b7053bc6ed5baa0b1 3892446 05_undisturbed_slow_rotation_with_breaks_B
6de97dce75cd8568bedeb4bd6b0b1916d8b768fe 3985202 06_undisturbed_fast_rotation_A
305918cf7a59bd42c2e0dfef18db9ead529bbf84 3830801 07_undisturbed_fast_rotation_B
1c52c15501be93d51b37dda1b43e2bdfe296f421 4071664 08_undisturbed_fast_rotation_with_breaks_A
3ad6fc70960835038f6f5e16f2e1747e5429ded6 3893155 09_undisturbed_fast_rotation_with_breaks_B
351670721ddf826f2d183c968f08deebcd550893 3530063 10_undisturbed_slow_translation_A
9c3d2351bd6ebed65a384cea01af3be2cd647ebd 3466956 11_undisturbed_slow_translation_B
c83450b5818222c52142bbacdf9941c4482cbdee 3428106 12_undisturbed_slow_translation_C
5c95281e5f49fe6efd394ab20c88024627b9632f ? 13_undisturbed_slow_translation_with_breaks_A
ddbb78bc46d140fe12e80a58387b3fef3ec6a676 3381452 14_undisturbed_slow_translation_with_breaks_B
110e4065d0486e7b14b2832b112c21d32f5c2f3a 3619717 15_undisturbed_fast_translation_A
d7c536e8e365d5853017d4a338144a157dbc5386 3747997 16_undisturbed_fast_translation_B
e27a9a7d85c96661ac61a8bab0aee218714c6b97 ? 17_undisturbed_fast_translation_with_breaks_A
412d42711d3ee963e99791c3d054ec0de0793cbb 3794019 18_undisturbed_fast_translation_with_breaks_B
5aff5c8dd0cd6bda6acad5a5da2529d56bd2a234 ? 19_undisturbed_slow_combined_240s
21c5a4cfb85842f980f9f4acfc1ef91d28a5bffe ? 20_undisturbed_slow_combined_360s
bdafa899ef89fd92c7130d9ed0ce0f4ee87ada31 4043263 21_undisturbed_fast_combined
92343877826e058d72fae514a7beb2e2da765701 ? 22_undisturbed_fast_combined_240s
5bb6d4f3395895187c0183cd56c5c186c3eeab82 ? 23_undisturbed_fast_combined_360s
1c291a9b45d0fb6976fda6c8410d29586e18e12c 3831116 24_disturbed_tapping_A
f4e19921a101aa103fe46b365ffca0a1af3840eb 3375244 25_disturbed_tapping_B
fb6333292df51fd33fa314bca8821fe8374da57e 3856675 26_disturbed_phone_vibration_A
fe3a8787c64e0d6eebdfe124c8dbe57435e559c1 3375667 27_disturbed_phone_vibration_B
08c6068f1dabf7e5c38e7202c750681d7732b668 3927956 28_disturbed_stationary_magnet_A
2f06ee286d8abd8412839fde46f7cb69012c8438 4007864 29_disturbed_stationary_magnet_B
d72faa47131b9651b1f6dd38d6054dacd7dc2e3d 3747043 30_disturbed_stationary_magnet_C
8aca3f1331f635da45ff52c6e00208a271a22226 3699928 31_disturbed_stationary_magnet_D
5ebe9c6621304a743c1286309487900a97bb3e18 3064358 32_disturbed_attached_magnet_1cm
cd7256024360474de5aea75980a459d8fd6152dd 3037631 33_disturbed_attached_magnet_2cm
e975f160e78a293b0936110114b80d3426751bd0 3097393 34_disturbed_attached_magnet_3cm
bd3959587e6a93db0fedbe9e248613a8cd20014b 2962905 35_disturbed_attached_magnet_4cm
05872a4a6e6f389e8b1727a4de970d41c693b621 3012196 36_disturbed_attached_magnet_5cm
0fc6b42ca2c481aa6fb55306dd6ea192571a5be3 ? 37_disturbed_office_A
9734771a85dbcc4d09750e9ad8957adf5ef9020b ? 38_disturbed_office_B
4596a374b9c24dc8adf6d351df75fde9f408973d ? 39_disturbed_mixed
"""


def _parse_manifest(text: str) -> tuple[BroadTrial, ...]:
    trials = []
    for line in text.strip().splitlines():
        sha1, size, name = line.split()
        trials.append(BroadTrial(int(name[:2]), name, sha1, None if size == "?" else int(size)))
    return tuple(trials)


#: The 39 BROAD trials, in order (``BROAD_TRIALS[k - 1].number == k``).
BROAD_TRIALS: tuple[BroadTrial, ...] = _parse_manifest(_MANIFEST)


# --------------------------------------------------------------------------------------
# The manifest and the cache
# --------------------------------------------------------------------------------------
def broad_names() -> list[str]:
    """The names of the 39 trials, e.g. ``"02_undisturbed_slow_rotation_B"``."""
    return [tr.name for tr in BROAD_TRIALS]


def broad_trial(trial: int | str | BroadTrial) -> BroadTrial:
    """The manifest entry of a trial given by number (1-39), name, file name or unique name prefix."""
    if isinstance(trial, BroadTrial):
        return trial
    if isinstance(trial, (int, np.integer)) and not isinstance(trial, bool):
        if 1 <= int(trial) <= len(BROAD_TRIALS):
            return BROAD_TRIALS[int(trial) - 1]
    elif isinstance(trial, str):
        key = trial.strip().removesuffix(".mat")
        if key.isdigit():
            return broad_trial(int(key))
        exact = [tr for tr in BROAD_TRIALS if tr.name == key]
        matches = exact or [tr for tr in BROAD_TRIALS if tr.name.startswith(key) or key in tr.name]
        if len(matches) == 1:
            return matches[0]
        if len(matches) > 1:
            raise IMULabError(
                f"BROAD trial {trial!r} is ambiguous: it matches {', '.join(t.name for t in matches)}; "
                "give the number or the full name"
            )
    raise IMULabError(
        f"there is no BROAD trial {trial!r}; give a number from 1 to {len(BROAD_TRIALS)} or a name such as "
        f"{BROAD_TRIALS[1].name!r} (imu_lab.recordings.datasets.broad_names() lists all {len(BROAD_TRIALS)})"
    )


def _user_cache_dir() -> Path:
    try:
        import platformdirs
    except ImportError:  # the same folders platformdirs would give
        if sys.platform == "win32":
            return Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local")) / "imu-lab" / "Cache"
        if sys.platform == "darwin":
            return Path.home() / "Library" / "Caches" / "imu-lab"
        return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "imu-lab"
    return Path(platformdirs.user_cache_dir("imu-lab", appauthor=False))


def data_dir() -> Path:
    """The imu-lab data folder: ``$IMU_LAB_DATA`` if set, else the user cache folder."""
    env = os.environ.get(ENV_DATA, "").strip()
    return Path(env).expanduser() if env else _user_cache_dir()


def broad_folder(cache_dir=None) -> Path:
    """The folder the BROAD trials are kept in: ``<data folder>/broad`` (or ``cache_dir``/broad)."""
    return (Path(cache_dir).expanduser() if cache_dir is not None else data_dir()) / "broad"


def broad_path(trial: int | str | BroadTrial, cache_dir=None) -> Path:
    """Where a trial's file is (or would be) kept in the cache."""
    return broad_folder(cache_dir) / (_plain_name(broad_trial(trial).name) + ".mat")


def broad_url(trial: int | str | BroadTrial, base_url: str | None = None) -> str:
    """The URL a trial is downloaded from (``base_url``, else ``$IMU_LAB_BROAD_URL``, else BROAD's)."""
    base = base_url or os.environ.get(ENV_BROAD_URL, "").strip() or BROAD_BASE_URL
    return base.rstrip("/") + "/" + broad_trial(trial).filename


def git_blob_sha1(data: bytes) -> str:
    """Git's object hash of a file's content: ``sha1(b"blob <len>\\0" + data)`` (hex)."""
    h = hashlib.sha1(b"blob %d\0" % len(data))
    h.update(data)
    return h.hexdigest()


def _mismatch(data: bytes, tr: BroadTrial) -> str | None:
    """None if ``data`` is the trial's file; otherwise what differs, in words."""
    got = git_blob_sha1(data)
    if got == tr.sha1:
        return None
    size = "" if tr.size is None or tr.size == len(data) else f"; {len(data)} bytes instead of {tr.size}"
    return f"its git blob sha1 is {got}, the manifest says {tr.sha1}{size}"


def _by_hand(tr: BroadTrial, url: str, dest: Path, lead: str = "Download") -> str:
    public = BROAD_BASE_URL + tr.filename
    also = "" if url == public else f" (or from BROAD itself: {public})"
    return (
        f"{lead} it by hand: open {url}{also} in a browser, or run\n"
        f'    curl -L -o "{dest}" {url}\n'
        f"and save it in the folder\n    {dest.parent}\nunder the name {tr.filename}, then run this again. "
        f"(That folder is the imu-lab data folder plus broad/; set the environment variable {ENV_DATA} "
        "to use another data folder.)"
    )


# --------------------------------------------------------------------------------------
# Download
# --------------------------------------------------------------------------------------
def _progress_line(label: str, done: int, total: int | None) -> str:
    if total:
        return f"\r{label}: {done / 1e6:5.1f} of {total / 1e6:.1f} MB ({100 * done / total:3.0f} %)"
    return f"\r{label}: {done / 1e6:5.1f} MB"


#: The most bytes a download of a trial whose size the manifest does not know may have (the known
#: ones are 3 to 4 MB; the longest trials are a few times that).
MAX_UNKNOWN_DOWNLOAD = 64 << 20


class _TooLong(OSError):
    """The download went on past its time limit, or sent more than it may."""


def _watched_opener(sockets: list) -> urllib.request.OpenerDirector:
    """A urllib opener that puts the socket of every connection it opens (redirects too) in ``sockets``."""
    def watched(base):
        class Connection(base):
            def connect(self):
                super().connect()
                sockets.append(self.sock)
        return Connection

    class HTTP(urllib.request.HTTPHandler):
        def http_open(self, req):
            return self.do_open(watched(http.client.HTTPConnection), req)

    class HTTPS(urllib.request.HTTPSHandler):
        def https_open(self, req):
            return self.do_open(watched(http.client.HTTPSConnection), req, context=self._context)

    return urllib.request.build_opener(HTTP, HTTPS)


def _download(url: str, dest, expected_size: int | None, progress: bool, timeout: float, label: str) -> None:
    """Copy ``url`` into the open file ``dest``: at most ``expected_size`` bytes (``MAX_UNKNOWN_DOWNLOAD`` if
    None), all of it within ``timeout`` s of wall-clock time, connecting, redirects and headers included: at the
    deadline a watchdog shuts the connection, so that no trickle of bytes keeps it going."""
    sockets: list = []
    fired = threading.Event()

    def cut():
        fired.set()
        for sock in sockets:
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass

    watchdog = threading.Timer(timeout, cut)
    watchdog.daemon = True
    watchdog.start()
    try:
        _copy(_watched_opener(sockets), url, dest, expected_size, progress, timeout, label)
    except Exception as e:
        if fired.is_set():
            raise _TooLong(f"the download took longer than the time limit of {timeout:g} s; the server or the "
                           "connection is too slow") from e
        raise
    finally:
        watchdog.cancel()
    if fired.is_set():  # it ended as the watchdog cut it: what arrived may be short
        raise _TooLong(f"the download took longer than the time limit of {timeout:g} s; the server or the "
                       "connection is too slow")


def _copy(opener, url: str, dest, expected_size: int | None, progress: bool, timeout: float, label: str) -> None:
    cap = expected_size if expected_size is not None else MAX_UNKNOWN_DOWNLOAD
    whose = "the manifest gives this trial" if expected_size is not None else "a trial of unknown size may have"
    req = urllib.request.Request(url, headers={"User-Agent": "imu-lab (courseware)"})
    with opener.open(req, timeout=timeout) as resp:
        length = resp.headers.get("Content-Length")
        if length and length.isdigit() and int(length) > cap:
            raise _TooLong(f"the server announces {int(length)} bytes, more than the {cap} bytes {whose}")
        total = int(length) if length and length.isdigit() else expected_size
        done, shown = 0, -1
        while chunk := resp.read1(1 << 16):  # whatever has arrived, up to 64 KiB: the cap holds while reading
            done += len(chunk)
            if done > cap:
                raise _TooLong(f"the server sent more than the {cap} bytes {whose}")
            dest.write(chunk)
            pct = int(100 * done / total) if total else done >> 20
            if progress and pct != shown:
                shown = pct
                print(_progress_line(label, done, total), end="", flush=True)
        if progress:
            print(_progress_line(label, done, total), flush=True)
        if length and length.isdigit() and done != int(length):
            raise http.client.IncompleteRead(b"", int(length) - done)


def fetch_broad(
    trial: int | str | BroadTrial,
    *,
    download: bool = True,
    base_url: str | None = None,
    cache_dir=None,
    progress: bool = True,
    timeout: float = 300.0,
) -> Path:
    """The path of a verified copy of a BROAD trial in the cache, downloading it if needed.

    ``timeout`` (s) limits the whole download, wall-clock (connecting, and waiting for a slow
    server, included); a download is also cut off past the manifest's size of the file (64 MB
    where the manifest does not know it).

    A file already in the cache is used only if its git blob hash matches the manifest; a
    file that does not match is removed. A download is written to a temporary file in the
    same folder, checked, and renamed only when it matches. ``download=False`` never goes
    to the network. Any failure raises :class:`IMULabError` with the URL to download the
    file by hand and the folder to put it in.
    """
    tr = broad_trial(trial)
    dest = broad_path(tr, cache_dir)
    url = broad_url(tr, base_url)
    removed = ""
    if dest.is_dir():
        raise IMULabError(
            f"the cache path of BROAD trial {tr.name}, {dest}, is a folder, not the trial's file; move or remove "
            f"that folder (or set {ENV_DATA} to use another data folder) and run this again"
        )
    if dest.exists():
        try:
            data = dest.read_bytes()
        except OSError as e:
            raise IMULabError(f"cannot read the cached BROAD trial {dest}: {e.strerror or e}; remove it, or set "
                              f"{ENV_DATA} to use another data folder") from e
        why = _mismatch(data, tr)
        if why is None:
            return dest
        dest.unlink()
        removed = f" The file that was in the cache did not match the manifest ({why}) and has been removed."
    if not download:
        raise IMULabError(f"BROAD trial {tr.name} is not in the cache ({dest}).{removed}\n" + _by_hand(tr, url, dest))
    try:
        dest.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(dir=dest.parent, prefix=f".{tr.name}.", suffix=".part")
    except OSError as e:
        raise IMULabError(
            f"cannot write in the data folder {dest.parent}: {e}; set {ENV_DATA} to a folder you can write"
        ) from e
    tmp = Path(tmp_name)
    try:
        try:
            with os.fdopen(fd, "wb") as f:
                _download(url, f, tr.size, progress, timeout, f"BROAD {tr.filename}")
        except (OSError, http.client.HTTPException, ValueError) as e:  # _TooLong is an OSError
            code = getattr(e, "code", None)
            reason = f"HTTP {code} {e.reason}" if code else (getattr(e, "reason", None) or e)
            raise IMULabError(
                f"could not download BROAD trial {tr.name} from {url} ({reason}).{removed}\n" + _by_hand(tr, url, dest)
            ) from e
        why = _mismatch(tmp.read_bytes(), tr)
        if why is not None:
            raise IMULabError(
                f"the download of BROAD trial {tr.name} from {url} is corrupt or incomplete: {why}. "
                f"It was discarded and nothing was saved.{removed}\nTry again, or "
                + _by_hand(tr, url, dest, lead="download")
            )
        os.replace(tmp, dest)
    finally:
        if tmp.exists():
            tmp.unlink()
    return dest


# --------------------------------------------------------------------------------------
# Reading a trial
# --------------------------------------------------------------------------------------
def enu_to_nwu(q_enu) -> np.ndarray:
    """Convert body -> ENU quaternions [w, x, y, z] to body -> NWU: ``q_z(-90 deg) (x) q_ENU``.

    Works on (4,) or (N, 4); NaN rows stay NaN.
    """
    return quat_multiply(_Q_ENU_TO_NWU, np.asarray(q_enu, dtype=float))


def _mat_array(d: dict, key: str, width: int | None, n: int | None, path: Path) -> np.ndarray:
    raw = np.asarray(d[key])
    if raw.dtype.kind not in "biuf":
        what = {"U": "text (a MATLAB char array)", "S": "text", "O": "a cell array or struct",
                "c": "complex numbers"}.get(raw.dtype.kind, f"{raw.dtype} values")
        raise IMULabError(f"{path.name}: {key!r} holds {what}; BROAD's structure has real numbers there. The file "
                          "is damaged or not a BROAD trial: re-download it, or load another structure with "
                          "imu_lab.load_mat")
    a = raw.astype(float)
    if width is not None:
        if a.ndim != 2 or a.shape[1] != width or (n is not None and a.shape[0] != n):
            want = f"({n if n is not None else 'N'}, {width})"
            raise IMULabError(f"{path.name}: {key!r} has shape {a.shape}, BROAD's structure has {want}")
    return a


def _segments_from_movement(t: np.ndarray, moving: np.ndarray) -> dict[str, tuple[float, float]]:
    idx = np.flatnonzero(moving)
    if idx.size == 0:
        return {"rest": (float(t[0]), float(t[-1]))}
    first, last = int(idx[0]), int(idx[-1])
    segs = {}
    if first >= 2:
        segs["rest"] = (float(t[0]), float(t[first - 1]))
    segs["movement"] = (float(t[first]), float(t[last]))
    if last <= t.size - 3:
        segs["rest_end"] = (float(t[last + 1]), float(t[-1]))
    return segs


def _trial_info(info, fallback: str) -> tuple[str, str]:
    """The trial name and its one-line description from BROAD's ``info`` text."""
    text = str(np.asarray(info).ravel()[0]) if np.size(info) else ""
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    for i, line in enumerate(lines):
        if line.startswith("Trial:"):
            about = lines[i + 1] if i + 1 < len(lines) else ""
            return line[len("Trial:"):].strip() or fallback, about
    return fallback, ""


def read_broad_mat(path) -> Recording:
    """Load a MATLAB file in BROAD's structure (a trial, or a file written the same way).

    No hash check here (:func:`load_broad` checks trials from the manifest). See the module
    docstring for the keys, units and the ENU -> NWU conversion of the reference.
    """
    path = as_path(path, "read_broad_mat")
    if not path.exists():
        raise IMULabError(f"no file at {path}; check the path (relative paths start at {Path.cwd()})")
    try:
        d = scipy.io.loadmat(path)
    except NotImplementedError as e:  # MATLAB v7.3 files are HDF5
        raise IMULabError(f"{path.name} is a MATLAB v7.3 (HDF5) file; BROAD's data_mat/ files are v5: use those") from e
    except (OSError, ValueError, TypeError, scipy.io.matlab.MatReadError) as e:
        raise IMULabError(f"{path.name} is not a readable MATLAB .mat file ({e}); re-download it") from e
    need = ("imu_acc", "imu_gyr", "imu_mag", "opt_quat", "movement", "sampling_rate")
    missing = [k for k in need if k not in d]
    if missing:
        have = sorted(k for k in d if not k.startswith("__"))
        raise IMULabError(
            f"{path.name} is not in BROAD's structure: it lacks {', '.join(missing)} (it has {', '.join(have)}); "
            "for other .mat files use imu_lab.load_mat with a column mapping"
        )
    acc = _mat_array(d, "imu_acc", 3, None, path)
    n = acc.shape[0]
    gyr = _mat_array(d, "imu_gyr", 3, n, path)
    mag = _mat_array(d, "imu_mag", 3, n, path)
    q_enu = _mat_array(d, "opt_quat", 4, n, path)
    fs = _mat_array(d, "sampling_rate", None, None, path).ravel()
    if fs.size != 1 or not np.isfinite(fs[0]) or not MIN_RATE <= fs[0] <= MAX_RATE:
        raise IMULabError(
            f"{path.name}: sampling_rate must be one number from {MIN_RATE:g} Hz to {MAX_RATE:g} Hz (an IMU's rate; "
            f"BROAD records at {2000 / 7:.1f} Hz); got {np.asarray(d['sampling_rate']).ravel()[:3].tolist()}. The "
            "file is damaged or was written with the rate in another unit"
        )
    fs = float(fs[0])
    fits = infer_unit("mag", mag)
    if fits is not None and UNIT_FACTORS["mag"][fits] > 1:  # gauss or tesla: numbers far too small for uT
        med = float(np.nanmedian(np.linalg.norm(mag, axis=1)))
        raise IMULabError(
            f"{path.name}: imu_mag does not look like uT, BROAD's unit: its median |m| is {med:.3g}, and the Earth's "
            f"field is 25 to 65 uT; the numbers fit {'gauss' if fits == 'gauss' else 'tesla'}. Multiply imu_mag by "
            f"{UNIT_FACTORS['mag'][fits]:g} before saving the file, or load it with imu_lab.load_mat(path, "
            f"{{'acc': 'imu_acc', 'gyr': 'imu_gyr', 'mag': 'imu_mag'}}, units={{'mag': '{fits}'}}, fs=...)"
        )
    moving = _mat_array(d, "movement", None, None, path).ravel() != 0
    if moving.size != n:
        raise IMULabError(f"{path.name}: movement has {moving.size} entries for {n} samples")
    t = np.arange(n) / fs
    extras = {"movement": moving}
    if "opt_pos" in d:
        pos = _mat_array(d, "opt_pos", 3, n, path)
        extras["ref_pos"] = np.column_stack([pos[:, 1], -pos[:, 0], pos[:, 2]])  # ENU -> NWU
    info = d.get("info", np.array([""]))
    trial, about = _trial_info(info, path.stem)
    converted = "Reference converted from ENU to NWU: q_NWU = q_z(-90 deg) * q_ENU."
    if "Trial:" in str(np.asarray(info).ravel()[0] if np.size(info) else ""):
        name = f"BROAD {trial} ({BROAD_CREDIT})"
        provenance = (
            f"BROAD trial {trial}" + (f" ({about})" if about else "") + ": real IMU (myon aktos-t) with optical "
            f"motion-capture reference (OptiTrack); from {BROAD_REPO} (data_mat/{path.name}); licence {BROAD_LICENSE}; "
            f"credit: {BROAD_CITATION}. {converted}")
    else:  # BROAD's layout, but not one of its trials (its info names no trial): say only what the file says
        name = f"{path.stem} (BROAD layout)"
        provenance = (f"{path.name}: a MATLAB file in BROAD's structure whose info names no BROAD trial, so its "
                      f"sensor and reference are whatever its maker recorded. {converted}")
    rec = Recording(
        t=t,
        acc=acc,
        gyr=gyr,
        mag=mag,
        ref_quat=enu_to_nwu(q_enu),
        name=name,
        provenance=provenance,
        simulated=False,
        mag_rate=held_rate(mag, t),
        segments=_segments_from_movement(t, moving),
        extras=extras,
    )
    return rec


def reference_check(rec: Recording, segment: str = "rest") -> dict:
    """Check a recording's reference frame: gravity must point up and the horizontal field north.

    Returns ``gravity`` (the mean over the ``segment`` of ``q acc q*``, m/s^2, NWU: about
    [0, 0, +9.8] if the reference is right), ``field`` (the mean over all rows of ``q mag q*``,
    uT: x > 0 and y near 0 if the world x axis is magnetic north), ``heading_deg`` (the
    direction of that horizontal field, deg from north; 0 if right) and ``nan_fraction``
    (the share of rows without a reference).
    """
    from ..rotations import quat_rotate

    if rec.ref_quat is None or rec.mag is None:
        raise IMULabError(f"recording {rec.name!r} needs a reference (ref_quat) and a magnetometer for this check")
    ok = np.all(np.isfinite(rec.ref_quat), axis=1)
    part = rec.segment(segment)
    ok_part = np.all(np.isfinite(part.ref_quat), axis=1)
    if not ok_part.any() or not ok.any():
        raise IMULabError(f"recording {rec.name!r} has no reference samples in {segment!r}")
    gravity = quat_rotate(part.ref_quat[ok_part], part.acc[ok_part]).mean(axis=0)
    field = quat_rotate(rec.ref_quat[ok], rec.mag[ok]).mean(axis=0)
    return {
        "gravity": gravity,
        "field": field,
        "heading_deg": float(np.degrees(np.arctan2(field[1], field[0]))),
        "nan_fraction": float(1.0 - ok.mean()),
    }


def _local_file(trial) -> Path | None:
    """``trial`` as the path of a file on disk, if it names one (a Path, or text with a folder or ``.mat``)."""
    if isinstance(trial, os.PathLike):
        return Path(trial)
    if isinstance(trial, str) and ("/" in trial or "\\" in trial or Path(trial).is_file()):
        return Path(trial)
    return None


def load_broad(
    trial: int | str | BroadTrial | os.PathLike,
    *,
    download: bool = True,
    base_url: str | None = None,
    cache_dir=None,
    progress: bool = True,
) -> Recording:
    """A BROAD trial as a :class:`Recording` (real data, reference in NWU); downloads it once.

    ``trial`` is a number (1-39), a name, or the **path of a BROAD .mat file you already have**
    (``load_broad("downloads/02_undisturbed_slow_rotation_B.mat")``): a file named like a trial is
    checked against the manifest (a file that differs is refused; load a file you changed, or
    one in BROAD's structure under another name, with :func:`read_broad_mat`), and is never
    copied into the cache. Example: ``rec = load_broad(2)``. See :func:`fetch_broad` for the
    cache and the checks, and the module docstring for the channels, frames and the credit
    the licence asks for.
    """
    local = _local_file(trial)
    if local is not None:
        if not local.is_file():
            raise IMULabError(f"no file at {local}; check the path (relative paths start at {Path.cwd()}), or give "
                              "a trial number (1-39) to download it")
        known = [tr for tr in BROAD_TRIALS if tr.filename == local.name]
        if known:
            why = _mismatch(local.read_bytes(), known[0])
            if why is not None:
                raise IMULabError(
                    f"{local} is named like BROAD trial {known[0].name}, but it is not that trial's file: {why}. "
                    "Download it again (load_broad(" + str(known[0].number) + ")), or, for a file you changed on "
                    "purpose, use imu_lab.recordings.datasets.read_broad_mat(path)"
                )
        return read_broad_mat(local)
    return read_broad_mat(
        fetch_broad(trial, download=download, base_url=base_url, cache_dir=cache_dir, progress=progress)
    )

