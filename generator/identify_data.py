"""Recorded motion for identification: reading CSV and NPZ files into checked arrays.

CSV: one header line of comma-separated column names, then one row of numbers per sample:

    t, q1..qn, [qd1..qdn, qdd1..qddn,] tau1..taun

Joint columns are named either by 1-based index (``q1``, ``qd1``, ``qdd1``, ``tau1``) or by the
chain's joint name (``q_right_j0``, ``qd_right_j0``, ``qdd_right_j0``, ``tau_right_j0``: the
names ``robot-dyngen excite`` writes); the order of the columns is free, extra columns are
an error (a typo would otherwise be ignored). qd and qdd come together or not at all; without
them they are estimated from q (identify.savitzky_golay).

NPZ: arrays ``t`` (N,), ``q`` (N, n), ``tau`` (N, n) and optionally ``qd``, ``qdd`` (N, n);
other arrays are ignored (an excitation NPZ can be extended with ``tau``), except ``period``
[s] and ``harmonics`` (scalars) of a periodic excitation (``robot-dyngen excite`` writes the
period and its Fourier coefficients ``a`` of shape (n, harmonics), which give the harmonics):
with them, and without qd and qdd, those come from the periodic fit of identify.periodic_fit
instead of the Savitzky-Golay filter.

Units: t [s], q [rad | m], qd [rad/s | m/s], qdd [rad/s^2 | m/s^2], tau [N m | N].
Every error is a DataError whose message starts with the file name.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .description import Chain
from .identify import HARMONICS_MAX, DataError, count, positive_number

QUANTITIES = ("q", "qd", "qdd", "tau")


@dataclass(frozen=True)
class MotionData:
    """Samples of a recorded motion: t (N,) [s]; q, tau (N, n); qd, qdd (N, n) or None;
    period [s] and harmonics of a periodic excitation, or None (module docstring)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray | None
    qdd: np.ndarray | None
    tau: np.ndarray
    source: str = ""
    period: float | None = None
    harmonics: int | None = None


def _columns(chain: Chain, quantity: str) -> list[tuple[str, str]]:
    """(index name, joint name) of each joint's column of one quantity."""
    return [(f"{quantity}{i + 1}", f"{quantity}_{name}") for i, name in enumerate(chain.joint_names)]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_csv(path: Path, chain: Chain) -> MotionData:
    """Read a CSV file (module docstring) for ``chain``."""
    try:
        with open(path, encoding="utf-8") as fh:
            header = fh.readline()
            body = fh.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise DataError(f"{path}: cannot read: {exc}") from None
    names = [h.strip() for h in header.strip().split(",")]
    if not names or names[0] != "t":
        raise DataError(f"{path}: the first line must be a header starting with 't' "
                        f"(t,q1..q{chain.n},[qd..,qdd..],tau1..tau{chain.n}), got {header.strip()[:80]!r}")
    if len(set(names)) != len(names):
        raise DataError(f"{path}: duplicate columns in the header")
    index = {nm: k for k, nm in enumerate(names)}
    rows = [r for r in body.splitlines() if r.strip()]
    data = np.empty((len(rows), len(names)))
    for k, row in enumerate(rows):
        cells = row.split(",")
        if len(cells) != len(names):
            raise DataError(f"{path}: line {k + 2} has {len(cells)} values, the header {len(names)}")
        try:
            data[k] = [float(c) for c in cells]
        except ValueError:
            c, cell = next((c, cell) for c, cell in enumerate(cells) if not _is_number(cell))
            raise DataError(f"{path}: line {k + 2}, column {names[c]!r:.40}: expected a number"
                            f"{' (seconds)' if c == 0 else ''}, got {cell.strip()!r:.40}") from None
    used = {"t"}
    arrays: dict[str, np.ndarray | None] = {}
    for qty in QUANTITIES:
        cols = []
        for by_index, by_name in _columns(chain, qty):
            hit = [c for c in (by_index, by_name) if c in index]
            cols.append(hit[0] if hit else None)
        if all(c is None for c in cols):
            arrays[qty] = None
            continue
        missing = [_columns(chain, qty)[i][0] for i, c in enumerate(cols) if c is None]
        if missing:
            raise DataError(f"{path}: columns {', '.join(missing)} are missing ({qty} needs one "
                            f"column per joint: {qty}1..{qty}{chain.n} or {qty}_<joint name>)")
        used.update(cols)
        arrays[qty] = data[:, [index[c] for c in cols]]
    extra = [nm for nm in names if nm not in used]
    if extra:
        raise DataError(f"{path}: unknown columns {', '.join(extra[:6])}; valid: t, q1..q{chain.n}, "
                        f"qd.., qdd.., tau1..tau{chain.n} (or q_<joint>, ... with joints "
                        f"{', '.join(chain.joint_names)})")
    for qty in ("q", "tau"):
        if arrays[qty] is None:
            raise DataError(f"{path}: no {qty} columns ({qty}1..{qty}{chain.n}); they are required")
    return MotionData(data[:, index["t"]], arrays["q"], arrays["qd"], arrays["qdd"],  # type: ignore[arg-type]
                      arrays["tau"], str(path))  # type: ignore[arg-type]


# The largest array an NPZ may hold, uncompressed [bytes]: an hour at 1 kHz of 7 joints' q, qd,
# qdd and tau takes 0.8 GB. A member's size is checked, from the zip directory and from its .npy
# header, before anything is decompressed (a zip bomb or a header claiming 10^12 elements is an
# error, not an out-of-memory crash).
NPZ_MAX_BYTES = 2 ** 31
_NPZ_READ = frozenset({"t", "q", "qd", "qdd", "tau", "period", "harmonics", "a"})


def _npz_arrays(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an NPZ file that identification reads (_NPZ_READ), each checked for size
    and type (real numbers) before it is decompressed."""
    import zipfile
    import zlib
    from numpy.lib import format as npy

    def refuse(why: str) -> DataError:
        return DataError(f"{path}: not a readable .npz file: {why}")

    arrays: dict[str, np.ndarray] = {}
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                name = info.filename[:-4]
                if not info.filename.endswith(".npy") or name not in _NPZ_READ:
                    continue                      # other arrays are ignored, never decompressed
                if info.file_size > NPZ_MAX_BYTES + 4096:
                    raise refuse(f"array {name!r:.60} is {info.file_size:,} bytes uncompressed; at "
                                 f"most {NPZ_MAX_BYTES:,} are read (split the recording)")
                with archive.open(info) as member:
                    version = npy.read_magic(member)
                    if version == (1, 0):
                        shape, _, dtype = npy.read_array_header_1_0(member)
                    elif version == (2, 0):
                        shape, _, dtype = npy.read_array_header_2_0(member)
                    else:
                        raise refuse(f"array {name!r:.60}: .npy format {version} is not read "
                                     "(numpy.save writes 1.0 or 2.0)")
                if dtype.kind not in "iuf" or dtype.hasobject:     # not datetime, text, bool
                    raise refuse(f"array {name!r:.60} holds {dtype}, expected real numbers"
                                 f"{' (seconds)' if name == 't' else ''}")
                nbytes = int(np.prod(shape, dtype=object)) * dtype.itemsize
                if nbytes > NPZ_MAX_BYTES:
                    raise refuse(f"array {name!r:.60} declares shape {shape} ({nbytes:,} bytes); "
                                 f"at most {NPZ_MAX_BYTES:,} are read (split the recording)")
                with archive.open(info) as member:
                    arrays[name] = npy.read_array(member, allow_pickle=False)
    except DataError:
        raise
    except (zipfile.BadZipFile, zlib.error, OSError, ValueError, EOFError, RuntimeError,
            NotImplementedError, KeyError) as exc:
        raise refuse(str(exc) or type(exc).__name__) from None
    return arrays


def read_npz(path: Path, chain: Chain) -> MotionData:
    """Read an NPZ file (module docstring) for ``chain``."""
    arrays = _npz_arrays(path)
    missing = [k for k in ("t", "q", "tau") if k not in arrays]
    if missing:
        raise DataError(f"{path}: arrays {', '.join(missing)} are missing; expected t (N,), "
                        f"q (N, {chain.n}), tau (N, {chain.n}) and optionally qd, qdd")
    period, harmonics = arrays.get("period"), arrays.get("harmonics")
    if harmonics is None and period is not None and "a" in arrays and arrays["a"].ndim == 2:
        harmonics = arrays["a"].shape[1]
    if (period is None) != (harmonics is None):
        raise DataError(f"{path}: a periodic excitation needs both 'period' and 'harmonics' "
                        "(or its coefficients 'a', shape (n, harmonics))")
    if period is not None:
        for name, value in (("period", period), ("harmonics", harmonics)):
            if np.ndim(value) and np.size(value) != 1:
                raise DataError(f"{path}: '{name}' must be a scalar, got an array of shape "
                                f"{np.shape(value)}")
        try:
            period = positive_number(np.reshape(period, ())[()], "period")
            harmonics = count(np.reshape(harmonics, ())[()], "harmonics", 1, HARMONICS_MAX)
        except DataError as exc:
            raise DataError(f"{path}: {exc} (of the periodic excitation)") from None
    return MotionData(arrays["t"], arrays["q"], arrays.get("qd"), arrays.get("qdd"), arrays["tau"],
                      str(path), period, harmonics)


def read_data(path: str | Path, chain: Chain) -> MotionData:
    """Read recorded motion from a .csv or .npz file (module docstring)."""
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: no such file")
    if path.suffix.lower() == ".csv":
        return read_csv(path, chain)
    if path.suffix.lower() == ".npz":
        return read_npz(path, chain)
    raise DataError(f"{path}: expected a .csv or .npz file")
