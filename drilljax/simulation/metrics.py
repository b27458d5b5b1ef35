"""Summary metrics of a simulation, as jax functions of its outputs.

Whirl amplitude is the largest radial displacement of a point over the final
window, its whirl speed the largest lateral speed there, and the impactor speed
the largest speed of the impactor at a collar point relative to its station;
stick-slip is flagged when the bit speed in that window falls below
``stick_threshold`` times the top-drive speed or rises above
``overspeed_threshold`` times it; impacts are contact onsets over the whole run;
the impact rate counts contact onsets per impactor and second over the final
window; the contact fraction is the share of the window an impactor spends
touching its wall, averaged over the impactors; the impact speed is the mean
speed at which the impactors approach their walls, along the line of centres,
at the last sample before each contact onset in the final window (the input
velocity of the paper's coefficient of restitution, Eq. 3). All three are read
from the sampled contact state (``save_rate``): a contact shorter than the
sample interval (a Hertz impact lasts about 1 ms) may fall between samples, so
compare them only between runs saved at the same rate.

Whirl direction: the orbit's angular speed at a point, ``(u x u') / |u|^2`` (rad/s, positive
counter-clockwise like the spin), over the final window, against the top-drive speed: its
mean ratio (`whirl_rate_ratio`; about 1 for synchronous forward whirl, ``-R / c`` for a
face of radius R rolling on a hole that leaves it the clearance c) and the share of samples in
which it turns against the spin (`backward_whirl_fraction`). Wall contact (a case with a
borehole, `drilljax.model.case.Wall`): the wall's normal force at a site, peak and RMS over the
final window, and the share of the window it touches.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from drilljax._config import ONE_SHOT
from drilljax.model.case import Case
from drilljax.model.modal import RPM
from drilljax.physics.smoothing import safe_norm
from drilljax.simulation.simulate import Result

REPORTED_POINTS = ("B", "C", "D")


def point_rows(case: Case, result: Result, points=REPORTED_POINTS) -> dict[str, int]:
    """Row of each named point (those the case has) in the result's node list."""
    pos = {n: i for i, n in enumerate(result.nodes)}
    named = dict(case.points)
    return {p: pos[named[p]] for p in points if p in named and named[p] in pos}


def window_mask(case: Case, result: Result):
    """True at the samples of `result` inside the final window (``simulation.window`` s)."""
    return result.ts >= result.ts[-1] - case.simulation.window


def _window_peak(case: Case, result: Result, x):
    """Largest value of the series `x` (time first, >= 0) over the final window."""
    return jnp.max(jnp.where(window_mask(case, result), x, 0.0))


def radius(result: Result, row: int):
    """Radial displacement (m) of one node over time."""
    return safe_norm(result.outputs["lateral"][:, row])


def amplitude(case: Case, result: Result, point: str):
    """Peak radial displacement (m) of a named point over the final window."""
    return _window_peak(case, result, radius(result, point_rows(case, result, (point,))[point]))


def whirl_growth_rate(case: Case, result: Result, point: str):
    """Growth rate (1/s) of a named point's whirl: ``ln(a1 / a0) / window``, with ``a1`` its
    amplitude over the final window and ``a0`` over the window before it. About 0 for a settled
    whirl, the real part of the unstable mode for one that grows on it, NaN where the earlier
    window holds no motion (a pinned point, or a run shorter than two windows)."""
    r = radius(result, point_rows(case, result, (point,))[point])
    w = case.simulation.window
    earlier = (result.ts >= result.ts[-1] - 2 * w) & (result.ts < result.ts[-1] - w)
    a1, a0 = _window_peak(case, result, r), jnp.max(jnp.where(earlier, r, 0.0))
    two_windows = result.ts[-1] - result.ts[0] >= 2 * w - 1e-12  # else the earlier window is cut short
    ok = two_windows & (a0 > 0) & (a1 > 0)
    return jnp.where(ok, jnp.log(jnp.where(ok, a1 / jnp.where(ok, a0, 1.0), 1.0)) / w, jnp.nan)


GROWTH_PIECES = 8  # spans of `whirl_growth_fit`


def whirl_growth_fit(case: Case, result: Result, point: str, pieces: int = GROWTH_PIECES):
    """Growth rate (1/s) of a named point's whirl fitted over the final two windows, with its
    standard error: the final ``2 window`` seconds are cut into `pieces` equal spans, and the
    logarithm of the peak radius over each is fitted by a straight line in time (least squares).
    The standard error comes from the scatter of the peaks about that line (``pieces - 2``
    degrees of freedom), so a whirl whose size merely fluctuates, as an impacting one does,
    gets a rate near 0 with an error that covers it, and one growing on an unstable mode a rate
    many errors above 0. ``(rate, stderr)``, both NaN where the run is shorter than two windows
    or the point does not move in every span."""
    if pieces < 3:
        raise ValueError(f"pieces: need at least 3 spans for a line and its scatter, got {pieces}")
    r = radius(result, point_rows(case, result, (point,))[point])
    t, span = result.ts, 2.0 * case.simulation.window
    start = t[-1] - span
    piece = jnp.clip(jnp.floor((t - start) / (span / pieces)), 0, pieces - 1)
    inside = t >= start - 1e-12
    peaks = jnp.stack([jnp.max(jnp.where(inside & (piece == k), r, 0.0)) for k in range(pieces)])
    ok = (t[-1] - t[0] >= span - 1e-12) & jnp.all(peaks > 0)
    y = jnp.log(jnp.where(ok, peaks, 1.0))
    x = (jnp.arange(pieces) + 0.5) * (span / pieces)
    x = x - jnp.mean(x)
    rate = jnp.sum(x * (y - jnp.mean(y))) / jnp.sum(x**2)
    resid = y - jnp.mean(y) - rate * x
    stderr = jnp.sqrt(jnp.sum(resid**2) / (pieces - 2) / jnp.sum(x**2))
    return jnp.where(ok, rate, jnp.nan), jnp.where(ok, stderr, jnp.nan)


def whirl_speed(case: Case, result: Result, point: str):
    """Peak lateral speed (m/s) of a named point over the final window: ``r w`` on a circular
    whirl of radius ``r`` at ``w`` rad/s (the paper's velocity plots, Figs 7-9)."""
    row = point_rows(case, result, (point,))[point]
    return _window_peak(case, result, safe_norm(result.outputs["lateral_velocity"][:, row]))


def impactor_stations(case: Case, points=REPORTED_POINTS) -> dict[str, int]:
    """Impactor index of each named point (those the case has) that a simulated impactor's station
    sits on (none with ``impactors.enabled = false``; a station between nodes is no point's)."""
    if not case.impactors.enabled or case.impactors.count == 0:
        return {}
    stations = list(case.impactors.nodes)
    named = dict(case.points)
    return {p: stations.index(named[p]) for p in points if p in named and named[p] in stations}


def whirl_rate(result: Result, row: int):
    """The orbit's angular speed (rad/s) of one node over time, ``(u x u') / |u|^2``; 0 on the axis."""
    u, v = result.outputs["lateral"][:, row], result.outputs["lateral_velocity"][:, row]
    r2 = jnp.sum(u**2, -1)
    return jnp.where(r2 > 0, (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) / jnp.where(r2 > 0, r2, 1.0), 0.0)


def _window_mean(case: Case, result: Result, x):
    m = window_mask(case, result)
    return jnp.sum(jnp.where(m, x, 0.0)) / jnp.sum(m)


def whirl_rate_ratio(case: Case, result: Result, point: str):
    """Mean orbit angular speed of a named point over the final window / the top-drive speed (-)."""
    return _window_mean(case, result, whirl_rate(result, point_rows(case, result, (point,))[point])) / case.spin


def backward_whirl_fraction(case: Case, result: Result, point: str):
    """Share of the final window's samples in which a named point's orbit turns against the spin (-):
    0 for forward whirl, 1 for backward whirl throughout."""
    w = whirl_rate(result, point_rows(case, result, (point,))[point])
    return _window_mean(case, result, (w * case.spin < 0).astype(float))


def whirl_direction(fraction: float, moves: bool) -> str:
    """``forward`` / ``backward`` (under a tenth, over nine tenths of the window backward), ``mixed``,
    or ``none`` for a point that does not move (a pinned one)."""
    if not moves:
        return "none"
    return "backward" if fraction > 0.9 else "forward" if fraction < 0.1 else "mixed"


def wall_sites(case: Case) -> dict[str, int]:
    """Site index (in `Case.wall`) of each named point that is a borehole-wall contact site."""
    at = {n: i for i, n in enumerate(case.wall.nodes)}
    return {p: at[n] for p, n in case.points if n in at}


def wall_force_peak(case: Case, result: Result, point: str | None = None):
    """Largest normal force (N) of the wall over the final window, at a named point's site or, with
    no `point`, at any site (0 without a wall)."""
    f = result.outputs["wall_force"]
    if f.shape[-1] == 0:
        return jnp.zeros(())
    f = f if point is None else f[:, wall_sites(case)[point]][:, None]
    return jnp.max(jnp.where(window_mask(case, result)[:, None], f, 0.0))


def wall_force_rms(case: Case, result: Result, point: str):
    """RMS normal force (N) of the wall at a named point's site over the final window."""
    f = result.outputs["wall_force"][:, wall_sites(case)[point]]
    return jnp.sqrt(_window_mean(case, result, f**2))


def wall_contact_fraction(case: Case, result: Result, point: str | None = None):
    """Share of the final window in which a named point's site touches the wall or, with no
    `point`, the mean share over every site (0 without a wall)."""
    c = result.outputs["wall_contact"]
    if c.shape[-1] == 0:
        return jnp.zeros(())
    c = jnp.mean(c, -1) if point is None else c[:, wall_sites(case)[point]]
    return _window_mean(case, result, c)


def impactor_speed(case: Case, result: Result, point: str):
    """Peak speed (m/s) of the impactor at a named collar point relative to its station over the
    final window (the paper's Fig. 10: the velocity of the impactor with respect to the collar)."""
    i = impactor_stations(case, (point,))[point]
    return _window_peak(case, result, safe_norm(result.outputs["impactor_rel_velocity"][:, i]))


def rms_radius(case: Case, result: Result, point: str):
    """RMS radial displacement (m) of a named point over the final window."""
    r = radius(result, point_rows(case, result, (point,))[point])
    m = window_mask(case, result)
    return jnp.sqrt(jnp.sum(jnp.where(m, r**2, 0.0)) / jnp.sum(m))


def bit_speed_stats(case: Case, result: Result):
    """(min, max, mean) bit speed (rad/s) over the final window."""
    w = result.outputs["bit_speed"]
    m = window_mask(case, result)
    return (jnp.min(jnp.where(m, w, jnp.inf)), jnp.max(jnp.where(m, w, -jnp.inf)),
            jnp.sum(jnp.where(m, w, 0.0)) / jnp.sum(m))


def stick_slip_flag(case: Case, lo, hi):
    """Whether a bit speed range ``lo..hi`` (rad/s) over the final window is stick-slip: ``lo`` below
    ``simulation.stick_threshold`` times the top-drive speed or ``hi`` above
    ``simulation.overspeed_threshold`` times it (a jax bool; False for NaN speeds)."""
    sim = case.simulation
    return (lo < sim.stick_threshold * case.spin) | (hi > sim.overspeed_threshold * case.spin)


def _onsets(c):
    """``(t - 1, ni)``: True where the sampled contact state turns from 0 to 1."""
    return (c[1:] > 0.5) & (c[:-1] < 0.5)


def _window_onsets(case: Case, result: Result):
    """``(t - 1, ni)``: the contact onsets whose samples on both sides lie in the final window."""
    m = window_mask(case, result)
    return _onsets(result.outputs["contact"]) & m[1:, None] & m[:-1, None]


def contact_fraction(case: Case, result: Result):
    """Share of the final window's samples in which an impactor touches its wall, averaged
    over the impactors (0 with none): 1 for impactors riding the wall, small for bouncing."""
    c = result.outputs["contact"]
    if c.shape[-1] == 0:
        return jnp.zeros(())
    m = window_mask(case, result)
    return jnp.sum(jnp.where(m[:, None], c, 0.0)) / (jnp.sum(m) * c.shape[-1])


def impact_rate(case: Case, result: Result):
    """Contact onsets (0 -> 1 transitions of the sampled contact state) per impactor and
    second over the final window, 1/s (0 with no impactors)."""
    c = result.outputs["contact"]
    if c.shape[-1] == 0:
        return jnp.zeros(())
    m = window_mask(case, result)
    onset = _window_onsets(case, result)
    span = jnp.max(jnp.where(m, result.ts, -jnp.inf)) - jnp.min(jnp.where(m, result.ts, jnp.inf))
    return jnp.sum(onset) / (span * c.shape[-1])


def impact_speed(case: Case, result: Result):
    """Mean approach speed (m/s) of the impactors at their walls over the final window's
    contact onsets: the rate of change of the impactor's distance from its collar station,
    ``rel_pos . rel_vel / |rel_pos|``, at the last sample before each onset (0 with no
    onsets in the window, e.g. for impactors riding their walls throughout)."""
    c = result.outputs["contact"]
    if c.shape[-1] == 0:
        return jnp.zeros(())
    onset = _window_onsets(case, result)
    pos, vel = result.outputs["impactor_rel"][:-1], result.outputs["impactor_rel_velocity"][:-1]
    r2 = jnp.sum(pos**2, -1)
    r = jnp.sqrt(jnp.where(r2 > 0, r2, 1.0))  # double where: finite gradient at the cup's centre
    approach = jnp.where(r2 > 0, jnp.sum(pos * vel, -1) / r, 0.0)
    n = jnp.sum(onset)
    return jnp.sum(jnp.where(onset, approach, 0.0)) / jnp.maximum(n, 1)


def impacts(result: Result):
    """Number of contact onsets (0 -> 1 transitions of the sampled contact state), all impactors."""
    c = result.outputs["contact"]
    if c.shape[-1] == 0:
        return jnp.zeros((), dtype=int)
    return jnp.sum(_onsets(c))


# What `summary` (and so `drilljax simulate --json` and its summary.json) reports: key -> (unit,
# meaning). Per-point entries are objects keyed by point name (B, C, D, ...). "window": the
# final `simulation.window` seconds of the run.
SUMMARY_FIELDS = {
    "amplitude_mm": ("mm", "per point: whirl amplitude, the largest radial displacement over the window"),
    "rms_mm": ("mm", "per point: RMS radial displacement over the window"),
    "whirl_speed_mm_s": ("mm/s", "per point: largest lateral speed over the window"),
    "whirl_growth_per_s": ("1/s", "per point: ln(amplitude over the window / over the window before) / window; "
                                  "only where the run holds two windows and the point moves in both"),
    "whirl_growth_fit_per_s": ("1/s", "per point: rate, standard error and degrees of freedom of a line fitted to "
                                      "ln(peak radius) over 8 spans of the final two windows "
                                      "(metrics.whirl_growth_fit); only where the run holds two windows and the "
                                      "point moves in every span"),
    "impactor_speed_mm_s": ("mm/s", "per collar point with an impactor: its largest speed relative to the collar "
                                    "over the window"),
    "bit_rpm": ("rpm", "bit speed over the window: min, max, mean"),
    "top_drive_rpm": ("rpm", "the top-drive speed the bit is compared with (operation.rpm)"),
    "stick_slip": ("1", "true where the bit speed leaves simulation.stick_threshold to "
                        "simulation.overspeed_threshold times the top-drive speed over the window"),
    "impacts": ("1", "contact onsets over the whole run, all impactors"),
    "impact_rate": ("1/s", "contact onsets per impactor and second over the final window"),
    "contact_fraction": ("1", "share of impactor samples in contact over the final window"),
    "impact_speed": ("m/s", "mean approach speed of the impactors at their walls at the final window's "
                            "contact onsets"),
    "peak_contact_force_n": ("N", "largest impactor normal force over the run"),
    "whirl_rate_ratio": ("1", "per point: mean orbit angular speed over the window / top-drive speed (1: synchronous "
                              "forward whirl; negative: backward)"),
    "backward_whirl_fraction": ("1", "per point: share of the window in which the orbit turns against the spin"),
    "whirl_direction": ("-", "per point: forward, backward (under 0.1 / over 0.9 of the window backward) or mixed"),
    "wall_force_peak_n": ("N", "per borehole-wall site at a named point, and `any` site: largest wall normal force "
                               "over the window (0 without a borehole)"),
    "wall_force_rms_n": ("N", "per borehole-wall site at a named point: RMS wall normal force over the window"),
    "wall_contact_fraction": ("1", "per borehole-wall site at a named point, and the mean over `any` site: share of "
                                   "the window in contact with the wall"),
    "steps": ("1", "solver steps"),
    "ok": ("1", "true where the solve succeeded"),
    "buckled": ("1", "true where the string is statically unstable under its axial load"),
    "lowest_lateral_eigenvalue": ("rad^2/s^2", "lowest eigenvalue of the non-rotating lateral model (< 0: buckled)"),
}


@eqx.filter_jit(compiler_options=ONE_SHOT)
def _summary_values(case: Case, result: Result) -> dict:
    """Every number `summary` reports, as jax arrays computed in one compiled program (one
    program per case layout and run length, instead of one per array operation when run
    eagerly; a top-level program only, as `ONE_SHOT` requires): ``bit`` (min, max, mean
    rad/s), per point ``growth``, ``fit`` (rate, stderr), ``amplitude``, ``rms``, ``speed``
    (m, m/s), per moving point ``ratio`` and ``backward``, per collar point with an impactor
    ``impactor_speed``, per wall site at a named point ``wall_peak``, ``wall_rms``,
    ``wall_contact`` (with ``any`` for the first and the last), and the run's ``stick_slip``,
    ``impacts``, ``impact_rate``, ``contact_fraction``, ``impact_speed``,
    ``peak_contact_force``, ``ok`` and ``buckled``."""
    rows = point_rows(case, result)
    moving = [p for p in rows if p not in case.lateral_pins]
    sites = wall_sites(case)
    bit = bit_speed_stats(case, result)
    return dict(
        bit=bit,
        growth={p: whirl_growth_rate(case, result, p) for p in rows},
        fit={p: whirl_growth_fit(case, result, p) for p in rows},
        amplitude={p: amplitude(case, result, p) for p in rows},
        rms={p: rms_radius(case, result, p) for p in rows},
        speed={p: whirl_speed(case, result, p) for p in rows},
        ratio={p: whirl_rate_ratio(case, result, p) for p in moving},
        backward={p: backward_whirl_fraction(case, result, p) for p in moving},
        impactor_speed={p: impactor_speed(case, result, p) for p in impactor_stations(case)},
        wall_peak={p: wall_force_peak(case, result, p) for p in sites} | {"any": wall_force_peak(case, result)},
        wall_rms={p: wall_force_rms(case, result, p) for p in sites},
        wall_contact={p: wall_contact_fraction(case, result, p) for p in sites}
        | {"any": wall_contact_fraction(case, result)},
        stick_slip=stick_slip_flag(case, *bit[:2]),
        impacts=impacts(result),
        impact_rate=impact_rate(case, result),
        contact_fraction=contact_fraction(case, result),
        impact_speed=impact_speed(case, result),
        peak_contact_force=jnp.max(result.outputs["contact_force"], initial=0.0),
        ok=result.ok,
        buckled=result.buckled,
    )


def summary(case: Case, result: Result) -> dict:
    """JSON-ready summary (host values): amplitudes (mm), whirl speeds (mm/s), whirl growth rates
    (1/s, from the window before the final one to the final one, where the run holds both), the speeds of the
    impactors at the named collar points relative to the collar (mm/s), bit speed (rpm), stick-slip, impacts,
    impact rate (1/s per impactor), contact fraction, impact speed (m/s), whirl direction per point (mean
    rate / spin, backward share, forward/backward/mixed), the borehole wall's force and contact where the
    case has one, and whether the string is buckled
    (`Result.buckled`: its lateral motion then diverges, whatever the dampers); `SUMMARY_FIELDS`
    gives each key's unit and meaning. The numbers come from one compiled program (`_summary_values`)."""
    v = jax.device_get(_summary_values(case, result))
    host = lambda d, scale=1.0: {p: scale * float(x) for p, x in d.items()}  # noqa: E731
    lo, hi, mean = (float(x) / RPM for x in v["bit"])
    growth, amp, backward = host(v["growth"]), host(v["amplitude"]), host(v["backward"])
    fits = {p: dict(zip(("rate", "stderr"), (float(x) for x in f), strict=True)) | {"dof": GROWTH_PIECES - 2}
            for p, f in v["fit"].items()}
    return dict(
        amplitude_mm=host(v["amplitude"], 1e3),
        rms_mm=host(v["rms"], 1e3),
        whirl_speed_mm_s=host(v["speed"], 1e3),
        whirl_growth_per_s={p: g for p, g in growth.items() if np.isfinite(g)},
        whirl_growth_fit_per_s={p: f for p, f in fits.items() if np.isfinite(f["rate"]) and np.isfinite(f["stderr"])},
        impactor_speed_mm_s=host(v["impactor_speed"], 1e3),
        bit_rpm=dict(min=lo, max=hi, mean=mean),
        top_drive_rpm=float(case.operation.rpm),
        stick_slip=bool(v["stick_slip"]),
        impacts=int(v["impacts"]),
        impact_rate=float(v["impact_rate"]),
        contact_fraction=float(v["contact_fraction"]),
        impact_speed=float(v["impact_speed"]),
        peak_contact_force_n=float(v["peak_contact_force"]),
        whirl_rate_ratio=host(v["ratio"]),
        backward_whirl_fraction=backward,
        whirl_direction={p: whirl_direction(f, amp[p] > 0) for p, f in backward.items()},
        wall_force_peak_n=host(v["wall_peak"]),  # without a borehole: no sites, and 0 for `any`
        wall_force_rms_n=host(v["wall_rms"]),
        wall_contact_fraction=host(v["wall_contact"]),
        steps=int(result.steps),
        ok=bool(v["ok"]),
        buckled=bool(v["buckled"]),
        lowest_lateral_eigenvalue=float(result.lowest_lateral_eigenvalue),
    )
