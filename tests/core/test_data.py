"""Data files: round trips, byte-identical writes, and every consistency check."""

import numpy as np
import pytest

from piezostage import DataFileError
from piezostage.data import Record, RecordWriter, read_record, write_record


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


def test_repeated_column_is_refused(tmp_path):
    # two "y" columns: which one is the measurement cannot be told, so the file is refused
    # (before: the last one silently won)
    p = _write_csv(tmp_path / "dup.csv", [(0.0, 1, 0, 1), (1e-4, 1, 0, 1)], header="t,u,y,Y")
    with pytest.raises(DataFileError, match="column 'y' appears 2 times"):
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


@pytest.mark.parametrize("suffix", [".csv", ".mat"])
def test_streamed_record_is_the_whole_record_byte_for_byte(tmp_path, suffix):
    """RecordWriter fed by the stage's sink (blocks from its helper thread, the last chunk
    partial) writes the bytes write_record writes for the finished record."""
    from piezostage import signals
    from piezostage.stage import VirtualStage

    sig = signals.log_chirp(f0=10.0, duration=17.00013)  # 170 001 samples: 3 noise chunks
    stage = VirtualStage()
    with RecordWriter(tmp_path / f"s{suffix}", sig.t, meta={"seed": 4}) as w:
        resp = stage.simulate(sig.values, seed=4, t=sig.t, sink=w.write)
    whole = write_record(tmp_path / f"w{suffix}", Record(t=sig.t, u=resp.u, y=resp.y,
                                                          meta={"seed": 4}))
    assert (tmp_path / f"s{suffix}").read_bytes() == whole.read_bytes()


@pytest.mark.parametrize("suffix", [".csv", ".mat"])
def test_stream_missing_rows_out_of_order_or_nan_leaves_no_file(tmp_path, suffix):
    t = np.arange(6) * 1e-4
    p = tmp_path / f"x{suffix}"
    with pytest.raises(DataFileError, match="4 of 6 rows"):
        with RecordWriter(p, t) as w:
            w.write(0, 4, u=np.zeros(4), y=np.zeros(4))
    with pytest.raises(DataFileError, match="rows 2:4"):
        with RecordWriter(p, t) as w:
            w.write(2, 4, u=np.zeros(2), y=np.zeros(2))
    with pytest.raises(DataFileError, match="column y has a NaN or inf at sample 4"):
        with RecordWriter(p, t) as w:
            w.write(0, 3, u=np.zeros(3), y=np.zeros(3))
            w.write(3, 6, u=np.zeros(3), y=np.array([0.0, np.nan, 0.0]))
    assert list(tmp_path.iterdir()) == []


def test_a_failing_sink_fails_the_run_with_its_error(tmp_path):
    from piezostage.stage import VirtualStage

    calls = []

    def sink(k0, k1, **cols):
        calls.append(k0)
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space left"):
        VirtualStage().simulate(np.full(300_000, 75.0), sink=sink)
    assert calls[0] == 0


def test_simulate_with_the_chirp_made_during_the_run_is_the_plain_run(tmp_path):
    """simulate(fill=LogChirp.fill), the command chunk by chunk in the helper thread, gives the
    run on log_chirp's whole record, byte for byte, and a chunk outside the stack's range stops
    the run with the command's error."""
    from piezostage import ParameterError, signals
    from piezostage.stage import VirtualStage

    kw = dict(f0=10.0, duration=17.00013)  # 170 001 samples: 3 chunks, the last partial
    sig = signals.log_chirp(**kw)
    chirp = signals.LogChirp(**kw)
    stage = VirtualStage()
    plain = stage.simulate(sig.values, seed=4)
    u = np.empty(chirp.samples)
    with RecordWriter(tmp_path / "s.mat", sig.t) as w:
        made = stage.simulate(u, seed=4, t=sig.t, sink=w.write, fill=chirp.fill)
    for name in ("command", "u", "y", "y_true"):
        np.testing.assert_array_equal(getattr(made, name), getattr(plain, name))
    whole = write_record(tmp_path / "w.mat", Record(t=sig.t, u=plain.u, y=plain.y))
    assert (tmp_path / "s.mat").read_bytes() == whole.read_bytes()
    high = signals.LogChirp(**kw, offset=120.0)  # up to 170 V: past the stack's 150 V
    with pytest.raises(ParameterError, match="150"):
        stage.simulate(np.empty(high.samples), fill=high.fill)
    with pytest.raises(ParameterError, match="writable"):
        stage.simulate(np.empty(high.samples, dtype=np.float32), fill=high.fill)


def test_csv_metadata_reads_back_as_written(tmp_path):
    """``# key = value`` comments: numbers come back as the int or float written, text as text."""
    t = np.arange(4) * 1e-4
    meta = {"seed": 3, "kp": 642000.0, "ki": 7.16e7, "controller": "pi+ff+zpetc",
            "reference": "sine"}
    path = write_record(tmp_path / "r.csv", Record(t=t, u=np.ones(4), y=np.zeros(4), meta=meta))
    back = read_record(path).meta
    assert back == meta
    assert type(back["seed"]) is int and type(back["kp"]) is float
