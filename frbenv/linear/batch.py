"""The linear screen of N design points of one rotor in one call, on threads.

``screen_batch(design, values, speed_rpm)`` gives ``[evaluate_point(design, v, speed_rpm) for v in
values]``, bit for bit (tests/frbenv/test_linear_batch.py), computed on ``threads`` Python threads
over contiguous chunks of the batch. What makes threads pay: the speed-independent rotor is
assembled once for the batch (`frbenv.linear.system.prepare`), the film equilibria are numba
kernels that release the GIL, and the eigen-solution is NumPy's LAPACK driver, which releases it
too; one BLAS thread per analysis for the whole batch (`frbenv.infra.threads.blas_limit`).
The Python between them (parameters, assembly, labels) still takes turns.

Thread count: ``threads``, else the ``NUMBA_NUM_THREADS`` environment variable, else the cores
this process may use. Speed side by side: benchmarks/bench_linear_batch.py.
"""
from __future__ import annotations

import os
from typing import Mapping, Sequence

import numpy as np

from frbenv.infra.threads import blas_limit, in_batch_thread, run_chunks
from frbenv.model.design import Design

__all__ = ["default_threads", "screen_batch"]


def default_threads() -> int:
    """``NUMBA_NUM_THREADS`` if set, else the cores this process may use.

    Returns
    -------
    int
        At least 1.

    Raises
    ------
    InputError
        ``NUMBA_NUM_THREADS`` is set but not an integer.
    """
    env = os.environ.get("NUMBA_NUM_THREADS")
    if env:
        try:
            n = int(env)
        except ValueError:
            from frbenv.model.errors import InputError
            raise InputError(f"NUMBA_NUM_THREADS must be a positive integer, got {env!r}") from None
        if n >= 1:
            return n
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:              # not on Linux
        return max(1, os.cpu_count() or 1)


def _rows(values, names) -> list[dict]:
    from frbenv.model.errors import InputError
    if isinstance(values, np.ndarray):
        arr = np.asarray(values, dtype=float)
        if names is None:
            raise InputError("values given as an array need names= (the design parameters of its columns)")
        names = tuple(names)
        if arr.ndim != 2 or arr.shape[1] != len(names):
            raise InputError(f"values must be an (N, {len(names)}) array of {', '.join(names)}, got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise InputError("values must be finite")
        return [dict(zip(names, map(float, row))) for row in arr]
    for i, v in enumerate(values):
        if not isinstance(v, Mapping):
            raise InputError(f"values[{i}] must be a mapping of design parameters, got {type(v).__name__}")
    return [dict(v) for v in values]


def screen_batch(design: Design, values: Sequence[Mapping[str, float]] | np.ndarray, speed_rpm, *,
                 names: Sequence[str] | None = None, band_hz=None, model=None, threads: int | None = None,
                 frozen=None, progress=None, _stacklevel: int = 3) -> list:
    """Linear point metrics of ``design`` at many parameter points, on threads.

    Equal to `point_metrics` of `stability` at each point, bit for bit. Undamped local modes are
    left out of the metrics unless ``model.include_undamped``, with one `UndampedModeWarning` for
    the batch where that changed a point's min log dec (`frbenv.linear.points.warn_left_out`).

    Parameters
    ----------
    design : Design
    values : sequence of mapping, or (N, d) array
        ``{parameter: value}`` per point (`frbenv.model.parameters`; ``inner``/``outer`` are
        multipliers of the nominal clearances), or an array whose columns are ``names``.
    speed_rpm : float or sequence of float
        One speed for all points, or one per point, rpm.
    names : sequence of str, optional
        The parameters of the columns of an array ``values``.
    band_hz : (float, float), optional
        Frequency band of the modes counted, Hz (default: 1 Hz to the running speed).
    model : LinearModel, optional
        Film model options (None: the defaults).
    threads : int, optional
        Worker threads (default `default_threads`).
    frozen : optional
        The design's prepared rotor (`frbenv.linear.system.prepare`; None: prepared here).
    progress : callable, optional
        ``progress(n)``, called in this thread as each chunk of ``n`` points is done.

    Returns
    -------
    list of PointMetrics
        In the order of ``values``.

    Raises
    ------
    ValueError
        An unknown parameter or a value out of its range; `InputError` (a ``ValueError``) for values
        not finite, an array without ``names``, a negative speed or a speed count neither one nor one per point.

    Examples
    --------
    >>> from frbenv import load_design
    >>> points = screen_batch(load_design(), [{"inner": 1.0, "outer": 1.0}, {"inner": 1.2, "outer": 1.1}],
    ...                       220_000, threads=1)
    >>> [round(p.min_logdec, 1) for p in points]
    [-2.9, -2.6]
    """
    from frbenv.linear.modes import _check_speed
    from frbenv.linear.point_kernel import compiled_covers
    from frbenv.linear.system import LinearModel, prepare
    from frbenv.model.checks import integer
    from frbenv.model.errors import InputError
    from frbenv.model.parameters import apply_parameters, check_values
    rows = _rows(values, names)
    if np.ndim(speed_rpm) == 0:
        speeds = [_check_speed(speed_rpm)] * len(rows)
    else:
        speeds = [_check_speed(v) for v in speed_rpm]
        if len(speeds) != len(rows):
            raise InputError(f"speed_rpm has {len(speeds)} speeds for {len(rows)} points (one, or one per point)")
    n_threads = default_threads() if threads is None else integer(threads, "threads", low=1)
    if not rows:
        return []
    for r in rows:                     # bad parameters fail here, before any work (applied in the threads)
        check_values(r)
    if frozen is None:
        frozen = prepare(design) if model is None else prepare(design, model)
    lin = LinearModel() if model is None else model
    n_threads = min(n_threads, len(rows))
    if in_batch_thread():
        n_threads = 1                    # inside a batch's thread: this thread alone (no N x N, no pool waiting on itself)
    # chunks of a quarter of a thread's share (at most 32 points): a thread's Python (inputs, metrics)
    # overlaps the others' compiled work and no thread waits long for the last chunk
    size = max(1, min(32, -(-len(rows) // (4 * n_threads))))
    if n_threads == 1 and progress is None:
        size = len(rows)
    parts = [(a, min(a + size, len(rows))) for a in range(0, len(rows), size)]
    positive = all(v > 0 for v in speeds) or not design.fluid_film_bearings   # else stability's own error
    # the parameters change no bearing type, film model or thermal option: the design tells the path
    if positive and compiled_covers(design, lin, frozen.n_dof):
        def chunk(part):            # parameters applied in the threads: one thread's Python overlaps the others' kernels
            points = [apply_parameters(design, r) for r in rows[part[0]:part[1]]]
            inputs = _kernel_inputs(frozen, points, speeds[part[0]:part[1]], band_hz, lin)
            return _kernel_chunk(frozen, points, speeds[part[0]:part[1]], band_hz, lin, inputs)
    else:
        from frbenv.linear.points import stability_point

        def chunk(part):
            return [stability_point(apply_parameters(design, rows[i]), speeds[i], band_hz=band_hz, model=model,
                                    frozen=frozen) for i in range(*part)]
    with blas_limit(1):
        out = run_chunks(chunk, parts, n_threads,
                         None if progress is None else (lambda part: progress(part[1] - part[0])))
    flat = [p for part in out for p in part]
    if not lin.include_undamped:
        from frbenv.linear.points import warn_left_out
        warn_left_out(design, flat, stacklevel=_stacklevel)
    return flat


def _kernel_inputs(frozen, points, speeds, band_hz, model) -> dict:
    """The arrays of `frbenv.linear.point_kernel.points_kernel` for these points: each ring's
    inputs as `frbenv.films.state.ring_inputs` gives them to the ring equilibrium, the bands, the
    frozen shaft matrices and the labels' geometry."""
    from frbenv.films.state import fixed_ring_speed_ratio, ring_inputs
    from frbenv.linear.modes import label_geometry
    from frbenv.linear.point_kernel import N_IN
    from frbenv.model.units import GRAVITY_M_S2, RPM_TO_RAD_S
    n_r = len(frozen.design.fluid_film_bearings)
    film_in = np.empty((len(points), n_r, N_IN))
    visc = {}                           # the film viscosities once per oil object (ring_inputs' own call)
    for p, (point, speed) in enumerate(zip(points, speeds)):
        for b, (bearing, load) in enumerate(zip(point.fluid_film_bearings, frozen.loads_n)):
            ri, ci, li, ro, co, lo, _, wx, wy, mui, muo, wr_y = ring_inputs(
                "ring_equilibrium", bearing, speed, load, point.oil, visc.get(id(point.oil)), GRAVITY_M_S2)
            visc[id(point.oil)] = (mui, muo)
            film_in[p, b] = (ri, ci, li, ro, co, lo, mui, muo, wx, wy, wr_y, bearing.ring_mass)
    omega = np.array([s * RPM_TO_RAD_S for s in speeds])
    band = np.array([band_hz if band_hz is not None else (1.0, max(s / 60.0, 1.0)) for s in speeds], dtype=float)
    lam = fixed_ring_speed_ratio(model.ring_speed_ratio)
    Q, n1, n2 = label_geometry(frozen.design, frozen.rotor.node_z_m)
    jrows = np.array([frozen.journal_rows[b.node] for b in frozen.design.fluid_film_bearings], dtype=np.int64)
    return {"film_in": film_in, "omega": omega, "band": band, "pt": 1.0 if model.pressure_torque else 0.0,
            "lam_fixed": 0.0 if lam is None else lam, "jrows": jrows, "Q": np.ascontiguousarray(Q),
            "n1": int(n1), "n2": int(n2)}


def _kernel_chunk(frozen, points, speeds, band_hz, model, inputs) -> list:
    """The points through the compiled kernel (GIL released), then the one metrics definition;
    a point the kernel refuses goes the Python way, which raises its error."""
    from frbenv.films.short_ring import _N_OUT
    from frbenv.linear.labels import undamped_local
    from frbenv.linear.modes import SHAPES, logdec
    from frbenv.linear.points import metrics_of_modes, stability_point
    from frbenv.linear.point_kernel import points_kernel
    from frbenv.model.units import RAD_S_TO_HZ
    n = len(points)
    n_r = inputs["film_in"].shape[1]
    m = 2 * frozen.n_dof
    eq = np.empty((n, n_r, _N_OUT))
    lam_re, lam_im = np.empty((n, m)), np.empty((n, m))
    shape = np.empty((n, m), dtype=np.int64)
    damp_ld, node = np.empty((n, m)), np.empty((n, m), dtype=np.int64)
    n_modes, status = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    points_kernel(inputs["film_in"], inputs["omega"], inputs["band"], inputs["pt"],
                  inputs["lam_fixed"], frozen.M, frozen.K, frozen.C, frozen.G, inputs["jrows"],
                  np.ascontiguousarray(frozen.T), inputs["Q"], inputs["n1"], inputs["n2"], False,
                  eq, lam_re, lam_im, shape, damp_ld, node, n_modes, status)
    names = np.array(SHAPES + ("",), dtype=object)
    stations: dict = {}                 # node -> station name (frbenv.linear.labels.mode_station)
    out = []
    for k in range(n):
        if status[k] != 0:
            out.append(stability_point(points[k], speeds[k], band_hz=band_hz, model=model, frozen=frozen))
            continue
        q = int(n_modes[k])
        lam = np.empty(q, dtype=complex)
        lam.real, lam.imag = lam_re[k, :q], lam_im[k, :q]
        power = 0
        for r in range(n_r):
            power = power + (float(eq[k, r, 3 + 14]) + float(eq[k, r, 3 + 15 + 14]))
        ld = logdec(lam)
        undamped = station = None
        if (node[k, :q] >= 0).any():    # the kernel found undamped local modes: the one test again, their stations
            undamped = undamped_local(ld, damp_ld[k, :q]) & (node[k, :q] >= 0)     # NaN δ_C: False
            station = np.full(q, "", dtype=object)
            for j in np.flatnonzero(undamped):
                v = int(node[k, j])
                if v not in stations:
                    stations[v] = _node_station(frozen, v)
                station[j] = stations[v]
        out.append(metrics_of_modes(speeds[k], inputs["band"][k], lam.imag * RAD_S_TO_HZ, ld,
                                    names[shape[k, :q]], float(power) if n_r else 0.0, undamped=undamped,
                                    station=station, include_undamped=model.include_undamped))
    return out


def _node_station(frozen, node: int) -> str:
    """`frbenv.linear.labels.mode_station` of a mode moving most at shaft ``node``."""
    from frbenv.linear.labels import mode_station
    from frbenv.rotor import DOF_PER_NODE
    unit = np.zeros(frozen.rotor.n_dof)
    unit[DOF_PER_NODE * node] = 1.0
    return mode_station(frozen.design, unit, frozen.rotor.node_z_m)
