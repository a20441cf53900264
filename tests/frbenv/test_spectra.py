"""Waterfall, peak tracking, regimes, probe files and similarity on synthetic run-ups with known content.

The synthetic run-up (issue 5, part 7): speed ramp 10 → 220 krpm over 2 s sampled at 20 kHz; 1X of
5 µm; a component at a fixed 250 Hz of 8 µm from 60 to 120 krpm, conical (anti-phase at the two
journals); 0.45X of 6 µm above 150 krpm, cylindrical (in phase); an outer-film whirl at 0.475 Ω_r of
4 µm above 190 krpm (ring speed 0.15 Ω); a slow drift of 30 µm; white noise of 0.1 µm rms.
"""
import json
import math

import numpy as np
import pytest

from frbenv import spectra as sp
from frbenv.signal import regimes, series

FS = 20_000.0
A_1X, A_B, A_C, A_D = 5e-6, 8e-6, 6e-6, 4e-6
RSR = 0.15


def synthetic(*, f_b=250.0, seed=0, noise_m=0.1e-6, drift_m=30e-6, components=True):
    t = np.arange(int(2.0 * FS)) / FS
    speed = 10e3 + (220e3 - 10e3) * t / 2.0
    phi = 2 * np.pi * np.cumsum(speed / 60.0) / FS
    ring = RSR * speed
    phi_r = RSR * phi
    on_b = ((speed >= 60e3) & (speed < 120e3)).astype(float)
    on_c = (speed >= 150e3).astype(float)
    on_d = (speed >= 190e3).astype(float)
    sync = A_1X * np.cos(phi)
    b = A_B * on_b * np.cos(2 * np.pi * f_b * t + 0.3) if components else 0 * t
    c = A_C * on_c * np.cos(0.45 * phi + 1.0) if components else 0 * t
    d = A_D * on_d * np.cos(0.475 * phi_r + 2.0) if components else 0 * t
    drift = drift_m * (t / 2.0) ** 2
    noise = noise_m * np.random.default_rng(seed).standard_normal(len(t))
    station = sync + b + c + d + drift + noise
    journal_c = sync + b + c + d + 0.5 * drift
    journal_t = sync - b + c + d + 0.3 * drift       # Sub 1 anti-phase (conical), the rest in phase
    return dict(t=t, speed=speed, ring=ring, station=station, jc=journal_c, jt=journal_t, sync=sync + drift)


@pytest.fixture(scope="module")
def run():
    s = synthetic()
    wf = sp.waterfall(s["t"], s["speed"], s["station"], label="synthetic")
    return s, wf


def _inside(wf, s, lo_rpm, hi_rpm):
    """Segments lying wholly inside [lo, hi] (the component is on over the whole segment)."""
    a, b = s["speed"][wf.start], s["speed"][wf.stop - 1]
    return np.flatnonzero((a >= lo_rpm) & (b < hi_rpm))


def _column_near(peaks, j, target_hz):
    k = int(np.nanargmin(np.abs(peaks.frequency_hz[j] - target_hz)))
    return k


def test_segments_follow_the_rules(run):
    """Speed change ≤ 2 % and 1X sweep ≤ 1.5 bins unless the 10-revolution resolution rule lengthens them."""
    s, wf = run
    revs = wf.segment_s * wf.speed_hz
    revs_at_start = wf.segment_s * s["speed"][wf.start] / 60.0
    by_rules = (wf.speed_change <= 0.02 + 1e-9) & (wf.sweep_hz * wf.segment_s <= 1.5 + 1e-9)
    assert np.all(by_rules | (revs_at_start <= series.DEFAULT_MIN_REVOLUTIONS * 1.05))
    assert np.all(revs >= series.DEFAULT_MIN_REVOLUTIONS * 0.98)
    assert by_rules.mean() > 0.7
    assert np.all(np.diff(wf.t_s) > 0) and wf.stop[-1] == len(s["t"])
    assert wf.nfft >= series.ZERO_PAD * int((wf.stop - wf.start).max())


def test_waterfall_recovers_frequencies_and_amplitudes(run):
    """Known components come back within one frequency bin and 3 % in amplitude (issue 5, part 7)."""
    s, wf = run
    pk = sp.track_peaks(wf, ring_speed_rpm=s["ring"])
    # 1X: tracked (main-lobe energy) everywhere; spectrum peak where the sweep rule holds
    assert np.all(np.abs(pk.sync_frequency_hz - wf.speed_hz) <= wf.bin_hz)
    edges = np.array([60e3, 120e3, 150e3, 190e3])           # components switched on abruptly: splatter
    clean = ~np.any((s["speed"][wf.start, None] < edges) & (s["speed"][wf.stop - 1, None] >= edges), axis=1)
    assert clean.mean() > 0.9
    assert pk.sync_amplitude_um[clean] == pytest.approx(A_1X * 1e6, rel=0.03)
    swept_ok = np.flatnonzero(clean & (wf.sweep_hz * wf.segment_s <= 1.5 + 1e-9))
    assert len(swept_ok) > 0.7 * wf.n_segments
    for j in swept_ok:
        lobe = np.abs(wf.frequency_hz - wf.speed_hz[j]) <= 2 * wf.resolution_hz[j]
        assert wf.amplitude_um[j, lobe].max() == pytest.approx(A_1X * 1e6, rel=0.03)
    # fixed 250 Hz component, 60–120 krpm; 0.45X above 150 krpm; 0.475 Ω_r above 190 krpm
    cases = [(60e3, 120e3, lambda j: 250.0, A_B), (150e3, 1e9, lambda j: 0.45 * wf.speed_hz[j], A_C),
             (190e3, 1e9, lambda j: 0.475 * RSR * wf.speed_hz[j], A_D)]
    for lo, hi, target, amp in cases:
        segs = _inside(wf, s, lo, hi)
        assert len(segs) >= 5
        for j in segs:
            k = _column_near(pk, j, target(j))
            assert abs(pk.frequency_hz[j, k] - target(j)) <= wf.bin_hz
            assert pk.amplitude_um[j, k] == pytest.approx(amp * 1e6, rel=0.03)
            i = int(np.argmin(np.abs(wf.frequency_hz - target(j))))
            assert wf.amplitude_um[j, i - 3:i + 4].max() == pytest.approx(amp * 1e6, rel=0.03)
        if lo == 190e3:
            assert pk.ring_ratio[segs, _column_near(pk, segs[0], target(segs[0]))] == pytest.approx(0.475, abs=0.01)


def test_detrending_removes_the_drift():
    """A 30 µm quadratic drift alone leaves < 0.01 µm in the waterfall; mean removal alone leaves > 0.1 µm."""
    s = synthetic(components=False, noise_m=0.0)
    drift = 30e-6 * (s["t"] / 2.0) ** 2
    wf = sp.waterfall(s["t"], s["speed"], drift)
    assert wf.amplitude_um.max() < 0.01
    j = wf.n_segments - 2                                   # same segment, mean removed only
    seg = drift[wf.start[j]:wf.stop[j]]
    w = np.hanning(len(seg))
    naive = 2 * np.abs(np.fft.rfft((seg - seg.mean()) * w, wf.nfft)) / w.sum() * 1e6
    assert naive.max() > 0.1
    with_1x = sp.waterfall(s["t"], s["speed"], s["sync"])   # 1X + drift: nothing below 0.3X
    low = np.abs(with_1x.frequency_hz) < 0.3 * with_1x.speed_hz[:, None]
    assert with_1x.amplitude_um[low].max() < 0.02


def test_regimes_speed_ranges_and_jumps(run):
    """Sub 1 60–120 krpm, sync to 150, Sub 2 above 150 with Sub 3 above 190 krpm; edges within one segment."""
    s, wf = run
    rs = sp.identify_regimes(wf, ring_speed_rpm=s["ring"], journals=(s["jc"], s["jt"]))
    assert [r.label for r in rs.regimes] == ["sync", "Sub 1", "sync", "Sub 2"]
    span = (s["speed"][wf.stop - 1] - s["speed"][wf.start])

    def one_segment(rpm):
        return span[int(np.argmin(np.abs(wf.speed_rpm - rpm)))]

    for tr, (true_rpm, kind) in zip(rs.transitions, [(60e3, "onset"), (120e3, "end"), (150e3, "onset")]):
        assert tr.kind == kind
        assert abs(tr.speed_rpm - true_rpm) <= one_segment(true_rpm)
    (sub3,) = rs.components["Sub 3"]
    assert abs(sub3[0] - 190e3) <= one_segment(190e3)
    assert rs.regimes[1].shape == "conical" and rs.regimes[3].shape == "cylindrical"
    assert rs.regimes[3].ratio == pytest.approx((0.45, 0.45), abs=0.005)
    assert not rs.clc.any() and rs.jumps == ()
    d = json.loads(json.dumps(rs.to_json_dict()))
    assert d["regimes"][1]["text"] == "Sub 1 from 60 to 120 krpm"
    assert d["thresholds"]["outer_max_ring_ratio"] == 0.65 and d["thresholds"]["ring_speed"] == "given"


def test_jump_between_sub_regimes():
    """Sub 1 (conical, 250 Hz) jumping straight to Sub 2 (cylindrical, 0.45X) at 120 krpm is a 'jump'."""
    s = synthetic(components=False, noise_m=0.05e-6)
    t, speed = s["t"], s["speed"]
    phi = 2 * np.pi * np.cumsum(speed / 60.0) / FS
    b = A_B * ((speed >= 60e3) & (speed < 120e3)) * np.cos(2 * np.pi * 250.0 * t)
    c = A_C * ((speed >= 120e3) & (speed < 200e3)) * np.cos(0.3 * phi)
    x = s["station"] + b + c
    wf = sp.waterfall(t, speed, x)
    rs = sp.identify_regimes(wf, ring_speed_rpm=s["ring"], journals=(s["sync"] + b + c, s["sync"] - b + c))
    assert [r.label for r in rs.regimes] == ["sync", "Sub 1", "Sub 2", "sync"]
    (jump,) = rs.jumps
    assert (jump.from_label, jump.to_label) == ("Sub 1", "Sub 2")
    j = int(np.argmin(np.abs(wf.speed_rpm - 120e3)))
    assert abs(jump.speed_rpm - 120e3) <= s["speed"][wf.stop[j] - 1] - s["speed"][wf.start[j]]
    assert jump.frequency_before_hz == pytest.approx(250.0, abs=wf.bin_hz)
    assert jump.frequency_after_hz == pytest.approx(0.3 * 120e3 / 60, rel=0.03)


@pytest.mark.parametrize("lag_deg, shape", [(0.0, "cylindrical"), (40.0, "cylindrical"), (90.0, "mixed"),
                                            (140.0, "conical"), (180.0, "conical")])
def test_mode_shape_from_journal_phase(lag_deg, shape):
    """Phase between two journals at the sub-synchronous frequency: in phase → cylindrical, anti → conical."""
    t = np.arange(int(1.0 * FS)) / FS
    speed = np.full_like(t, 100e3)
    one_x = 5e-6 * np.cos(2 * np.pi * speed / 60 * t)
    a = one_x + 4e-6 * np.cos(2 * np.pi * 300.0 * t + 0.4)
    b = one_x + 3e-6 * np.cos(2 * np.pi * 300.0 * t + 0.4 - math.radians(lag_deg))
    wf = sp.waterfall(t, speed, a)
    pk = sp.track_peaks(wf, journals=(a, b))
    assert np.all(np.abs(pk.frequency_hz[:, 0] - 300.0) <= wf.bin_hz)
    wrapped = (pk.phase_deg[:, 0] + 180.0 - lag_deg) % 360.0 - 180.0
    assert np.all(np.abs(wrapped) < 1.0)
    assert set(pk.shape[:, 0]) == {shape}
    rs = sp.identify_regimes(wf, journals=(a, b))
    assert set(rs.labels) == {{"cylindrical": "Sub 2", "conical": "Sub 1", "mixed": "Sub 1/2"}[shape]}


def test_complex_spectrum_separates_forward_and_backward_whirl():
    """x + iy: forward circle of 3 µm at +400 Hz, backward circle of 1 µm at −250 Hz, nothing at their mirrors."""
    t = np.arange(int(1.0 * FS)) / FS
    speed = np.full_like(t, 100e3)
    z = (3e-6 * np.exp(2j * np.pi * 400.0 * t) + 1e-6 * np.exp(-2j * np.pi * 250.0 * t + 0.7j)
         + 5e-6 * np.exp(2j * np.pi * speed / 60 * t) + 20e-6 * t * (1 + 1j))
    wf = sp.waterfall(t, speed, z)
    assert wf.two_sided and wf.frequency_hz.min() < 0

    def amp(f):
        i = int(np.argmin(np.abs(wf.frequency_hz - f)))
        return wf.amplitude_um[:, i - 3:i + 4].max()

    assert amp(400.0) == pytest.approx(3.0, rel=0.03)
    assert amp(-250.0) == pytest.approx(1.0, rel=0.03)
    assert amp(-400.0) < 0.01 and amp(250.0) < 0.01
    pk = sp.track_peaks(wf)
    assert pk.frequency_hz[0, :2] == pytest.approx([400.0, -250.0], abs=wf.bin_hz)
    assert pk.amplitude_um[0, :2] == pytest.approx([3.0, 1.0], rel=0.03)
    assert pk.sync_amplitude_um == pytest.approx(5.0, rel=0.03)
    circle = 5e-6 * np.exp(2j * np.pi * speed / 60 * t) + 20e-6 * t * (1 + 1j)
    assert sp.displacement_envelope(t, speed, circle).peak_to_peak_um == pytest.approx(10.0, rel=0.005)


def test_clc_flag_needs_locked_films_and_large_eccentricity():
    """CLC where inner (journal − ring) and outer (ring) whirl share 300 Hz and both eccentricities ≥ 0.6."""
    s = synthetic(components=False)
    t, speed = s["t"], s["speed"]
    w300 = np.cos(2 * np.pi * 300.0 * t)
    inner = 4e-6 * ((speed >= 100e3) & (speed < 170e3)) * w300 + 2e-6 * np.cos(2 * np.pi * speed / 60 * t)
    outer_locked = 10e-6 * ((speed >= 130e3) & (speed < 170e3)) * w300
    outer_free = 10e-6 * ((speed >= 130e3) & (speed < 170e3)) * np.cos(2 * np.pi * 200.0 * t)
    e_in = np.full_like(t, 0.7)
    e_out = np.where((speed >= 130e3) & (speed < 170e3), 0.65, 0.3)
    wf = sp.waterfall(t, speed, s["station"] + inner)
    films = (sp.FilmSignals("compressor_side", inner, outer_locked, e_in, e_out),
             sp.FilmSignals("turbine_side", inner, outer_free, e_in, e_out))
    rs = sp.identify_regimes(wf, ring_speed_rpm=s["ring"], films=films)
    (lo, hi), = regimes._ranges(rs.speed_rpm, rs.clc)
    j = int(np.argmin(np.abs(wf.speed_rpm - 130e3)))
    seg = s["speed"][wf.stop[j] - 1] - s["speed"][wf.start[j]]
    assert abs(lo - 130e3) <= seg and abs(hi - 170e3) <= 2 * seg
    assert {b for names in rs.clc_bearings for b in names} == {"compressor_side"}
    assert rs.to_json_dict()["clc"][0]["start_rpm"] == pytest.approx(lo)
    small = (sp.FilmSignals("compressor_side", inner, outer_locked, e_in, np.full_like(t, 0.5)),)
    assert not sp.identify_regimes(wf, ring_speed_rpm=s["ring"], films=small).clc.any()


class _RunUpLike:
    """A stand-in with the attributes of the agreed RunUp interface (docs/runup.md), from synthetic arrays."""

    def __init__(self, s):
        n = len(s["t"])
        self.t_s, self.speed_rpm = s["t"], s["speed"]
        self.station_names, self.station_nodes = ("compressor_nose",), (0,)
        self.station_xy_m = np.stack([s["station"], np.roll(s["station"], 5)], axis=-1)[:, None, :]
        self.bearing_names = ("compressor_side", "turbine_side")
        self.journal_xy_m = np.stack([np.stack([s["jc"], 0 * s["jc"]], -1), np.stack([s["jt"], 0 * s["jt"]], -1)], 1)
        self.ring_xy_m = 0.2 * self.journal_xy_m
        self.ring_speed_ratio = np.full((n, 2), RSR)
        self.eccentricity = np.full((n, 2, 2), 0.2)
        self.contact = None

    def displacement(self, station, direction):
        i = self.station_names.index(station) if isinstance(station, str) else int(station)
        return self.station_xy_m[:, i, "xy".index(direction)]


def test_analyse_runup_like_object(run):
    """A RunUp-like result goes through the same code: ring speed, journals and films taken from it."""
    s, _ = run
    res = sp.analyse(_RunUpLike(s), station="compressor_nose", direction="x")
    assert [r.label for r in res.regimes.regimes] == ["sync", "Sub 1", "sync", "Sub 2"]
    assert res.regimes.ring_speed_source == "given" and res.regimes.shape_source == "journals"
    assert res.regimes.clc_evaluated and not res.regimes.clc.any()
    assert res.envelope.normalised.max() == 1.0


def test_envelope_peak_to_peak():
    """1X of 5 µm on a 30 µm drift: peak-to-peak 10 µm in every speed bin (drift detrended per bin)."""
    s = synthetic(components=False, noise_m=0.0)
    env = sp.displacement_envelope(s["t"], s["speed"], s["sync"], n_bins=80, label="a")
    assert len(env.speed_rpm) == 80
    assert env.peak_to_peak_um == pytest.approx(10.0, rel=0.01)
    raw = sp.displacement_envelope(s["t"], s["speed"], s["sync"], n_bins=80, detrend=False)
    assert raw.peak_to_peak_um.max() > 10.4


def test_read_probe_round_trip_and_missing_column(tmp_path):
    s = synthetic()
    n = 4000
    t, speed, x, y = s["t"][:n], s["speed"][:n], s["station"][:n], s["jc"][:n]
    for name in ("probe.csv", "probe.npz"):
        p = sp.write_probe(tmp_path / name, t, speed, x_m=x, y_m=y, ring_speed_rpm=s["ring"][:n])
        probe = sp.read_probe(p)
        np.testing.assert_array_equal(probe.t_s, t)
        np.testing.assert_array_equal(probe.displacement(direction="x"), x)
        np.testing.assert_array_equal(probe.displacement(direction="y"), y)
        np.testing.assert_array_equal(probe.ring_speed_rpm, s["ring"][:n])
        assert probe.displacement(direction="xy")[7] == x[7] + 1j * y[7]
    um = tmp_path / "probe_um.csv"
    um.write_text("# bench run 3\ntime_s,speed_rpm,displacement_um\n"
                  + "".join(f"{a:.6f},{b:.3f},{c * 1e6:.6f}\n" for a, b, c in zip(t, speed, x)))
    probe = sp.read_probe(um)
    assert probe.displacement() == pytest.approx(x, abs=1e-12)
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,displacement_m\n0,1e-6\n1e-4,2e-6\n")
    with pytest.raises(ValueError, match=r"bad\.csv.*'speed_rpm'"):
        sp.read_probe(bad)
    np.savez(tmp_path / "bad.npz", time_s=t, speed_rpm=speed, displacement_x_m=x)
    with pytest.raises(ValueError, match=r"bad\.npz.*'displacement_y_m'"):
        sp.read_probe(tmp_path / "bad.npz")
    np.savez(tmp_path / "nodisp.npz", time_s=t, speed_rpm=speed)
    with pytest.raises(ValueError, match=r"nodisp\.npz.*'displacement_m'"):
        sp.read_probe(tmp_path / "nodisp.npz")
    with pytest.raises(FileNotFoundError, match="nothere"):
        sp.read_probe(tmp_path / "nothere.csv")


def test_similarity(run):
    """similarity(a, a) = 1, scale-free, symmetric; a shifted sub-synchronous component lowers it."""
    s, wf = run
    assert sp.similarity(wf, wf) == pytest.approx(1.0, abs=1e-12)
    doubled = sp.waterfall(s["t"], s["speed"], 2.0 * s["station"])
    assert sp.similarity(wf, doubled) == pytest.approx(1.0, abs=1e-9)
    scores = {}
    for f_b in (260.0, 320.0, 400.0):
        o = synthetic(f_b=f_b, seed=1)
        other = sp.waterfall(o["t"], o["speed"], o["station"])
        scores[f_b] = sp.similarity(wf, other)
        assert sp.similarity(other, wf) == pytest.approx(scores[f_b], abs=1e-12)
    assert scores[320.0] < 0.95 and scores[400.0] < 0.95
    assert scores[260.0] > scores[320.0]
    o = synthetic(components=False, seed=2)
    assert sp.similarity(wf, sp.waterfall(o["t"], o["speed"], o["station"])) < scores[320.0]


def test_bad_input_is_rejected():
    s = synthetic(components=False)
    t, speed, x = s["t"], s["speed"], s["station"]
    with pytest.raises(ValueError, match="uniformly"):
        sp.waterfall(np.concatenate([t[:100], t[101:]]), speed[1:], x[1:])
    with pytest.raises(ValueError, match="signal_m"):
        sp.waterfall(t, speed, np.where(t > 1, np.nan, x))
    with pytest.raises(ValueError, match="overlap"):
        sp.waterfall(t, speed, x, overlap=1.0)
    with pytest.raises(ValueError, match="one length"):
        sp.waterfall(t, speed[:-1], x)
    with pytest.raises(ValueError, match="min_resolution_hz"):
        sp.waterfall(t, speed, x, min_resolution_hz=0.1)
    with pytest.raises(ValueError, match="sub_band"):
        sp.RegimeThresholds(sub_band=(0.5, 0.2))


def test_figures(run, tmp_path):
    """Every run-up figure draws from the results and saves (3D lines per segment, maps, envelope, orbits)."""
    from frbenv.plots import runup as pr
    import matplotlib.pyplot as plt
    s, wf = run
    rs = sp.identify_regimes(wf, ring_speed_rpm=s["ring"], journals=(s["jc"], s["jt"]))
    fig = pr.waterfall_3d(wf, max_lines=40)
    assert len(fig.axes[0].lines) == 40
    figs = [fig, pr.waterfall_map(wf, regimes=rs),
            pr.displacement_vs_speed([sp.displacement_envelope(s["t"], s["speed"], s["station"], label="a"),
                                      sp.displacement_envelope(s["t"], s["speed"], s["jt"], label="b")]),
            pr.orbits(_RunUpLike(s), [60e3, 150e3]), pr.compare(wf, wf)]
    assert "similarity 1.00" in figs[-1]._suptitle.get_text()
    for i, f in enumerate(figs):
        f.savefig(tmp_path / f"{i}.png", dpi=40)
        assert (tmp_path / f"{i}.png").stat().st_size > 1000
        plt.close(f)


def test_write_report_measured_vs_simulated(tmp_path):
    """The `frb waterfall FILE --compare SIM` path: files written, regimes and the similarity in the JSON."""
    from frbenv.plots import runup as pr
    s = synthetic()
    meas = sp.write_probe(tmp_path / "measured.csv", s["t"], s["speed"], x_m=s["station"], y_m=s["jc"])
    o = synthetic(f_b=320.0, seed=3)
    sim = sp.write_probe(tmp_path / "sim.npz", o["t"], o["speed"], displacement_m=o["station"])
    summary = pr.write_report(meas, tmp_path / "out", simulated=sim, dpi=30)
    for f in summary["files"]:
        assert (tmp_path / "out" / f).stat().st_size > 500
    assert {"compare.png", "orbits.png", "regimes.json"} <= set(summary["files"])
    assert [r["label"] for r in summary["regimes"]] == ["sync", "Sub 1/2", "sync", "Sub 1/2"]
    assert summary["thresholds"]["mode_shape"] == "not available"
    assert 0.5 < summary["compare"]["similarity"] < 0.95
    assert json.loads((tmp_path / "out" / "regimes.json").read_text())["compare"]["source"] == "sim"
