"""Data files: round trips, byte-identical writes, and every consistency check."""

import numpy as np
import pytest

from piezostage import DataFileError
from piezostage.data import Record, read_record, write_record


def _record(n=1000, with_r=True):
    t = np.arange(n) * 1e-4
    rng = np.random.default_rng(0)
    return Record(t=t, u=rng.uniform(0, 150, n), y=rng.normal(0, 1e-5, n),
                  r=rng.normal(0, 1e-5, n) if with_r else None, meta={"seed": 0})


@pytest.mark.parametrize("suffix", [".csv", ".mat"])
def test_round_trip(tmp_path, suffix):
    rec = _record()
    p = write_record(tmp_path / f"a{suffix}", rec)
    back = read_record(p)
    # both formats are exact: MAT holds the float64 bytes, CSV the shortest round-trip decimal
    for name in ("t", "u", "y", "r"):
        np.testing.assert_array_equal(getattr(back, name), getattr(rec, name))
    assert back.sample_time == pytest.approx(1e-4)


def test_csv_round_trip_is_exact_over_the_float64_range(tmp_path):
    """Shortest round-trip decimals: every float64 magnitude (subnormal to 1e308, signed
    zeros) reads back bit for bit."""
    rng = np.random.default_rng(3)
    n = 2000
    vals = rng.choice([-1.0, 1.0], n) * 10.0 ** rng.uniform(-320, 308, n)
    vals[:4] = [0.0, -0.0, 5e-324, np.finfo(float).max]
    rec = Record(t=np.arange(n) * 1e-4, u=vals, y=vals[::-1].copy(), meta={})
    back = read_record(write_record(tmp_path / "w.csv", rec))
    assert back.u.tobytes() == rec.u.tobytes() and back.y.tobytes() == rec.y.tobytes()


@pytest.mark.parametrize("suffix", [".csv", ".mat"])
def test_same_record_same_bytes(tmp_path, suffix):
    a = write_record(tmp_path / f"a{suffix}", _record())
    b = write_record(tmp_path / f"b{suffix}", _record())
    assert a.read_bytes() == b.read_bytes()


def test_optional_reference(tmp_path):
    p = write_record(tmp_path / "a.csv", _record(with_r=False))
    assert read_record(p).r is None


def _write_csv(path, rows, header="t,u,y"):
    path.write_text(header + "\n" + "\n".join(",".join(str(v) for v in r) for r in rows) + "\n")
    return path


def test_nan_is_refused(tmp_path):
    p = _write_csv(tmp_path / "nan.csv", [(0.0, 1.0, 0.0), (1e-4, float("nan"), 0.0), (2e-4, 1, 0)])
    with pytest.raises(DataFileError, match="column u has a NaN"):
        read_record(p)


def test_non_uniform_time_is_refused(tmp_path):
    p = _write_csv(tmp_path / "nu.csv", [(0.0, 1, 0), (1e-4, 1, 0), (3e-4, 1, 0), (4e-4, 1, 0)])
    with pytest.raises(DataFileError, match="not uniformly sampled"):
        read_record(p)


def test_non_monotonic_time_is_refused(tmp_path):
    p = _write_csv(tmp_path / "nm.csv", [(0.0, 1, 0), (2e-4, 1, 0), (1e-4, 1, 0)])
    with pytest.raises(DataFileError, match="not strictly increasing"):
        read_record(p)


def test_missing_column_and_lengths(tmp_path):
    p = _write_csv(tmp_path / "mc.csv", [(0.0, 1), (1e-4, 1)], header="t,u")
    with pytest.raises(DataFileError, match="no column 'y'"):
        read_record(p)
    with pytest.raises(DataFileError, match="same length"):
        Record(t=np.arange(3.0), u=np.zeros(3), y=np.zeros(2))


def test_failed_write_leaves_no_file(tmp_path):
    with pytest.raises(DataFileError):
        write_record(tmp_path / "a.txt", _record())
    assert list(tmp_path.iterdir()) == []


def test_mat_writer_bytes_equal_scipy_savemat(tmp_path):
    """The streaming MAT writer produces scipy.io.savemat's bytes (header text aside)."""
    import scipy.io

    from piezostage.data._records import _MAT_HEADER

    rng = np.random.default_rng(3)
    n = 1001
    rec = Record(t=np.arange(n) * 1e-4, u=rng.uniform(0, 150, n), y=rng.normal(0, 1e-5, n),
                 r=rng.normal(0, 1e-5, n))
    write_record(tmp_path / "a.mat", rec)
    ref = tmp_path / "ref.mat"
    scipy.io.savemat(ref, {k: getattr(rec, k)[:, None] for k in "tuyr"}, format="5",
                     oned_as="column", do_compression=False)
    expected = bytearray(ref.read_bytes())
    expected[:116] = _MAT_HEADER.ljust(116, b" ")
    assert (tmp_path / "a.mat").read_bytes() == bytes(expected)
