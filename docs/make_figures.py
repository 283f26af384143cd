"""Figures and numbers of docs/identification.md on the measured data sets (../shared/data).

Run from the repository root: ``python docs/make_figures.py``. Writes
``docs/figures/p885_validation.png`` (P-885 piezo: Bouc-Wen and Prandtl-Ishlinskii fitted on
``Model_Vi_Do.dat``, validated on the nested minor loops of ``Test_Vi_Do_Di.dat``) and
``docs/figures/twomass_frf.png`` (two-mass bench: periodic FRF and the fitted model), and prints
the figures quoted in the docs. Data sets that are absent are skipped with a message.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from piezostage.data import read_record
from piezostage.identification import (
    estimate_frf,
    fit_transfer_function,
    identify_bouc_wen,
    identify_prandtl_ishlinskii,
    validate_model,
)
from piezostage.plotting import save_figure
from piezostage.plotting._common import new_figure

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / ".." / "shared" / "data"
OUT = ROOT / "docs" / "figures"


def p885() -> None:
    d = DATA / "piezo-p885-micromanipulator"
    if not (d / "Model_Vi_Do.dat").is_file():
        print(f"P-885 data not found at {d}: skipped")
        return
    cols = {"u": "1", "y": "5:um"}
    fit = read_record(d / "Model_Vi_Do.dat", columns=cols, sample_time=0.005)
    val = read_record(d / "Test_Vi_Do_Di.dat", columns=cols, sample_time=0.005, lag_samples=1)
    models = {}
    t0 = time.perf_counter()
    bw = identify_bouc_wen(fit, seed=0)
    print(f"P-885 Bouc-Wen (GA 200 x 20, initial state fit): {time.perf_counter() - t0:.1f} s, "
          f"VAF on the fit record {bw.vaf_percent:.3f} %; alpha {bw.model.alpha:.4f}, beta "
          f"{bw.model.beta:.4f} 1/V, gamma {bw.model.gamma:.4f} 1/V, d "
          f"{bw.model.d * 1e6:.3f} um/V, h0 {bw.model.rest_state * 1e6:.2f} um")
    models["Bouc-Wen"] = bw.model
    for n, m in ((16, 0), (32, 0), (16, 4)):
        res = identify_prandtl_ishlinskii(fit, n_play=n, n_deadzone=m)
        name = f"PI {n} plays" + (f" + {m} dead zones" if m else "")
        print(f"P-885 {name}: VAF on the fit record {res.vaf_percent:.3f} %, "
              f"{res.wall_time * 1e3:.0f} ms")
        models[name] = res.model
    for lag in (1, 0):
        v = val if lag else read_record(d / "Test_Vi_Do_Di.dat", columns=cols,
                                        sample_time=0.005)
        for name, mdl in models.items():
            for state in ("fit", "virgin", "exercised"):
                r = validate_model(mdl, v, initial_state=state)
                print(f"  validation (lag {lag}, state {state:9s}) {name:24s}: VAF "
                      f"{r.vaf_percent:.3f} %, RMS {r.rms_error * 1e6:.3f} um, max "
                      f"{r.max_error * 1e6:.2f} um")
    fig = new_figure(figsize=(12, 7), layout="constrained")
    axes = fig.subplots(2, 2)
    for col, name in enumerate(("Bouc-Wen", "PI 16 plays")):
        r = validate_model(models[name], val)
        ax = axes[0, col]
        ax.plot(val.u, val.y * 1e6, lw=0.5, color="0.5", label="measured (Test_Vi_Do_Di)")
        ax.plot(val.u, r.y_model * 1e6, lw=0.5, ls="--", label=f"{name}: VAF "
                f"{r.vaf_percent:.2f} %")
        ax.set_xlabel("u [V]")
        ax.set_ylabel("y [um]")
        ax.set_title(f"{name} fitted on Model_Vi_Do, validated on the minor loops")
        ax.legend(fontsize=8)
        ax = axes[1, col]
        ax.plot(val.t, (val.y - r.y_model) * 1e6, lw=0.5)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("measured - model [um]")
        for a in axes[:, col]:
            a.grid(alpha=0.3)
    save_figure(fig, OUT / "p885_validation.png", dpi=110)
    print(f"wrote {OUT / 'p885_validation.png'}")


def twomass() -> None:
    p = DATA / "twomass-motorbench-multisine" / "MultisineTypeA.mat"
    if not p.is_file():
        print(f"two-mass data not found at {p}: skipped")
        return
    rec = read_record(p, columns={"t": "time:us", "u": "iq_adx", "y": "theta_mx"})
    frf = estimate_frf(rec, periods=20, drop_periods=1, f_min=11.0, f_max=250.0)
    raw = estimate_frf(rec, method="fft", f_min=11.0, f_max=250.0)
    fit = fit_transfer_function(frf, 4, n_zeros=2, weighting="relative", delay="auto",
                                zoh=False)
    zf, pf = fit.zero_frequencies / (2 * np.pi), fit.natural_frequencies / (2 * np.pi)
    print(f"two-mass: {len(frf)} lines, mean coherence {np.mean(frf.coherence):.4f}; fit "
          f"{fit.fit_percent:.1f} %, plant delay {fit.plant_delay * 1e3:.3f} ms")
    print("  zeros (Hz, damping):", [(round(float(a), 2), round(float(b), 4))
                                     for a, b in zip(zf, fit.zero_damping_ratios, strict=True)])
    print("  poles (Hz, damping):", [(round(float(a), 2), round(float(b), 4))
                                     for a, b in zip(pf, fit.damping_ratios, strict=True)])
    db = 20 * np.log10(frf.magnitude)
    print(f"  FRF minimum {db.min():.1f} dB at {frf.frequency[np.argmin(db)]:.0f} Hz, maximum "
          f"{db.max():.1f} dB at {frf.frequency[np.argmax(db)]:.0f} Hz")
    f = frf.frequency
    g = fit.model(2j * np.pi * f) * np.exp(-2j * np.pi * f * fit.delay)
    fig = new_figure(figsize=(8, 6), layout="constrained")
    a1, a2 = fig.subplots(2, 1, sharex=True)
    a1.semilogx(raw.frequency, 20 * np.log10(raw.magnitude), lw=0.5, color="0.75",
                label="full-record FFT (20 periods, transient kept)")
    a1.semilogx(f, db, ".", ms=3, color="0.3", label="periodic: periods 2-20 averaged")
    a1.semilogx(f, 20 * np.log10(np.abs(g)), lw=1.2, label=f"4 poles, 2 zeros: fit "
                f"{fit.fit_percent:.1f} %")
    a2.semilogx(f, np.degrees(frf.phase), ".", ms=3, color="0.3")
    a2.semilogx(f, np.degrees(np.unwrap(np.angle(g))), lw=1.2)
    a1.set_ylabel("|theta_m / i_q| [dB re 1 rad/A]")
    a2.set_ylabel("phase [deg]")
    a2.set_xlabel("frequency [Hz]")
    a1.legend(fontsize=8)
    for a in (a1, a2):
        a.grid(alpha=0.3, which="both")
    save_figure(fig, OUT / "twomass_frf.png", dpi=110)
    print(f"wrote {OUT / 'twomass_frf.png'}")


def main() -> int:
    OUT.mkdir(parents=True, exist_ok=True)
    p885()
    twomass()
    return 0


if __name__ == "__main__":
    sys.exit(main())
