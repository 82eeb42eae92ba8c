"""The report of ``pitom run``: ``DIR/index.html``, one self-contained file.

The figures are matplotlib PNGs embedded as base64 data URIs (docs/programs.md says why: one file
that opens anywhere, offline, with no JavaScript library to ship or fetch, and the same pictures as
the rest of pitom's figures). The numbers are rendered from the run's JSON record, so the page and
``--json`` cannot disagree; each shown number carries ``data-key`` (its path in the record) and
``data-value`` (the record's value) for the browser test.
"""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path

import numpy as np

from .figures import _plt

_COLORS = {"conventional": "tab:red", "proposed": "tab:blue", "fspc": "tab:green"}
_STYLES = ["-", "--", ":", "-."]
# metrics shown in the summary table (the record holds them all), with their display precision
SUMMARY = (("cycle_time_s", 3), ("path_dev_max_mm", 3), ("path_dev_corner_mm", 3), ("vibration_mm", 4),
           ("motor_err_max_mrad", 3), ("torque_peak_pct", 1), ("speed_peak_pct", 1))


def _legend(ax, **kw) -> None:
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.tight_layout()
    fig.savefig(buf, format="png", dpi=90)
    _plt().close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def _plane(points):
    """Origin and two orthonormal in-plane directions (principal axes) of a point cloud (N, 3)."""
    c = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - c, full_matrices=False)
    return c, vt[0], vt[1] if vt.shape[0] > 1 else np.array([0.0, 0.0, 1.0])


def fig_paths(result) -> str:
    """TCP paths against the planned path, one panel per speed, waypoints and zones marked."""
    plt = _plt()
    runs = result.runs
    fig, axes = plt.subplots(1, len(runs), figsize=(5.2 * len(runs), 4.6), squeeze=False)
    for ax, run in zip(axes[0], runs):
        c, e1, e2 = _plane(np.vstack([run.planned_tcp, run.compiled.tcp_targets]))

        def proj(p):
            d = np.atleast_2d(p) - c
            return 1e3 * (d @ e1), 1e3 * (d @ e2)

        ax.plot(*proj(run.planned_tcp), color="0.75", lw=5, label="planned path", solid_capstyle="round")
        for case in run.cases:
            ax.plot(*proj(case.tcp), color=_COLORS.get(case.scheme.name, "k"), lw=1.1, label=case.scheme.name)
        pts = np.vstack([run.compiled.tcp_targets])
        x, y = proj(pts)
        ax.plot(*proj(run.planned_tcp[:1]), "ks", ms=6, label="start")
        ax.plot(x, y, "ko", ms=5, label="waypoints")
        for xi, yi, z, ins in zip(x, y, run.compiled.zones, run.compiled.instructions):
            if z > 0:
                ax.add_patch(plt.Circle((xi, yi), 1e3 * z, fill=False, ls=":", color="k", lw=0.8))
            ax.annotate(ins.target.name if ins.target is not None else "", (xi, yi), textcoords="offset points",
                        xytext=(5, 5), fontsize=8)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"{run.label}")
        ax.set_xlabel("along the path's main direction [mm]")
        ax.set_ylabel("across it, in the path's plane [mm]")
        ax.grid(alpha=0.3)
    _legend(axes[0][0], fontsize=7, loc="best")
    fig.suptitle("Tool path against the planned path (dotted circles: zones)")
    return _png(fig)


def fig_path_error(result) -> str:
    """Distance from the planned path along the path, one panel per speed."""
    plt = _plt()
    runs = result.runs
    fig, axes = plt.subplots(len(runs), 1, figsize=(10, 2.6 * len(runs) + 0.6), squeeze=False)
    for ax, run in zip(axes[:, 0], runs):
        from scipy.spatial import cKDTree

        tree = cKDTree(run.planned_tcp)
        for p, ins in zip(run.compiled.tcp_targets, run.compiled.instructions):
            s = 1e3 * run.planned_along[tree.query(p)[1]]
            ax.axvline(s, color="0.6", lw=0.8, ls=":")
            ax.annotate(ins.target.name if ins.target is not None else "", (s, 0), xytext=(2, 2),
                        textcoords="offset points", fontsize=8, color="0.4")
        for case in run.cases:
            ok = np.isfinite(case.dev)
            ax.plot(1e3 * case.along[ok], 1e3 * case.dev[ok], color=_COLORS.get(case.scheme.name, "k"), lw=1.1,
                    label=case.scheme.name)
        ax.set_ylabel("distance [mm]")
        ax.set_title(run.label, fontsize=9)
        ax.grid(alpha=0.3)
        _legend(ax, fontsize=7, loc="upper left")
    axes[-1, 0].set_xlabel("distance along the planned path [mm] (dotted: waypoints)")
    fig.suptitle("How far the tool is from the planned path, along the path")
    return _png(fig)


def _fastest(result):
    return max(result.runs, key=lambda r: -1.0 if r.speed is None else r.speed)


def fig_motor_errors(result) -> str:
    """Motor tracking errors per joint at the fastest speed."""
    plt = _plt()
    run = _fastest(result)
    dof = result.robot.dof
    cols = min(3, dof)
    rows = int(np.ceil(dof / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.6 * rows + 0.6), squeeze=False, sharex=True)
    for j in range(rows * cols):
        ax = axes[j // cols, j % cols]
        if j >= dof:
            ax.axis("off")
            continue
        for case in run.cases:
            ax.plot(case.motor_t, 1e3 * case.motor_err[:, j], color=_COLORS.get(case.scheme.name, "k"), lw=0.9,
                    label=case.scheme.name)
        ax.set_title(f"joint {j + 1}", fontsize=9)
        ax.set_ylabel("error [mrad]")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    _legend(axes[0, 0], fontsize=7)
    fig.suptitle(f"Motor position error (commanded − measured, joint side), {run.label}")
    return _png(fig)


def fig_limits(result) -> str:
    """Joint torques and speeds against their limits at the fastest speed, one column per scheme."""
    plt = _plt()
    run = _fastest(result)
    cases = run.cases
    fig, axes = plt.subplots(2, len(cases), figsize=(5.0 * len(cases), 5.6), squeeze=False, sharex=True)
    scale = 100.0 * result.options.torque_scale
    for k, case in enumerate(cases):
        for j in range(result.robot.dof):
            st = _STYLES[j // 10 % len(_STYLES)]
            axes[0, k].plot(case.t, 100 * case.u_frac[:, j], lw=0.9, ls=st, label=f"joint {j + 1}")
            axes[1, k].plot(case.t, 100 * case.qd_frac[:, j], lw=0.9, ls=st, label=f"joint {j + 1}")
        axes[0, k].axhline(100, color="k", lw=1.2)
        axes[0, k].axhline(scale, color="k", lw=0.8, ls="--")
        axes[1, k].axhline(100, color="k", lw=1.2)
        axes[0, k].set_title(case.scheme.name, fontsize=9)
        axes[0, k].set_ylabel("motor torque [% of peak]")
        axes[1, k].set_ylabel("joint speed [% of limit]")
        axes[1, k].set_xlabel("time [s]")
        for a in axes[:, k]:
            a.grid(alpha=0.3)
    _legend(axes[0, 0], fontsize=7, ncol=2)
    fig.suptitle(f"Torques and speeds against their limits, {run.label} "
                 f"(solid line: the limit; dashed: the {scale:.0f} % the planner may use)")
    return _png(fig)


def fig_phase_planes(result) -> str:
    """Each planned segment's s–ṡ phase plane at the fastest speed: its speed limit curve (KLC) and
    the planned profile."""
    plt = _plt()
    run = _fastest(result)
    segs = [s for s in run.traj.segments if s.plan is not None]
    n = max(1, len(segs))
    cols = min(3, n)
    rows = int(np.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.3 * cols, 3.2 * rows + 0.5), squeeze=False)
    ins = run.compiled.instructions
    for i in range(rows * cols):
        ax = axes[i // cols, i % cols]
        if i >= len(segs):
            ax.axis("off")
            continue
        seg = segs[i]
        plan = seg.plan
        s = np.linspace(0.0, 1.0, 201)
        klc = plan.klc
        ks = np.clip(s, klc.knots[0], klc.knots[-1])
        ax.plot(s, klc(ks), color="k", lw=1.2, ls="--", label="speed limit (KLC)")
        t = np.linspace(0.0, plan.duration, 301)
        prof = plan.at_time(t)
        ax.plot(np.asarray(prof[0]), np.asarray(prof[1]), color="tab:blue", lw=1.6, label="planned")
        k = int(seg.move_index)
        what = ins[k].what if 0 <= k < len(ins) else ""
        ax.set_title(f"{seg.kind} ({what}), {plan.dynamics_evaluations} DT", fontsize=9)
        ax.set_xlabel("path parameter s")
        ax.set_ylabel("ds/dt [1/s]")
        ax.grid(alpha=0.3)
    _legend(axes[0, 0], fontsize=7)
    fig.suptitle(f"Planned speed along each segment against its limit curve, {run.label}")
    return _png(fig)


def fig_vibration(result) -> str:
    """The TCP's distance from where it finally rests, after the reference stops, one panel per speed."""
    plt = _plt()
    runs = result.runs
    fig, axes = plt.subplots(1, len(runs), figsize=(4.6 * len(runs), 3.6), squeeze=False, sharey=True)
    for ax, run in zip(axes[0], runs):
        for case in run.cases:
            after = case.t >= case.t_stop
            if not after.any():
                continue
            rest = case.tcp[after][-max(1, int(0.1 / 2e-3)):].mean(axis=0)
            ax.plot(case.t[after] - case.t_stop, 1e3 * np.linalg.norm(case.tcp[after] - rest, axis=1),
                    color=_COLORS.get(case.scheme.name, "k"), lw=1.1, label=case.scheme.name)
        ax.set_title(run.label, fontsize=9)
        ax.set_xlabel("time after the reference stops [s]")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("distance from the final rest [mm]")
    _legend(axes[0, 0], fontsize=7)
    fig.suptitle("Residual vibration after the stop")
    return _png(fig)


FIGURES = (
    ("paths", "Tool path", fig_paths,
     "The tool centre point (TCP) in the plane of the path, for each speed and scheme, over the planned path; "
     "zones are the dotted circles inside which the path may round the corner."),
    ("path-error", "Path error along the path", fig_path_error,
     "How far the TCP is from the planned path at each point along it, while the reference moves."),
    ("motor-errors", "Motor tracking errors", fig_motor_errors,
     "The difference between where each motor is commanded and where its encoder says it is (joint side)."),
    ("limits", "Torques and speeds against their limits", fig_limits,
     "Each joint's motor torque and speed as a share of its limit: a curve at 100 % is an active limit."),
    ("phase-planes", "Planned segments in the phase plane", fig_phase_planes,
     "For each segment the planned path speed ds/dt against the path parameter s, under the speed limit curve "
     "(KLC) that the joint speed limits set; the planner's cost in dynamics evaluations (DT) is in the title."),
    ("vibration", "Residual vibration after the stop", fig_vibration,
     "The TCP's distance from where it finally comes to rest, after the reference has stopped."),
)


def _num(value, digits: int, key: str) -> str:
    if value is None:
        return f'<td class="num" data-key="{html.escape(key)}" data-value="null">–</td>'
    return (f'<td class="num" data-key="{html.escape(key)}" data-value="{value!r}">'
            f"{value:.{digits}f}</td>")


_STYLE = """
body{font-family:system-ui,sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:3px 7px}
td.num{text-align:right;font-variant-numeric:tabular-nums}th{background:#f3f3f3}
.stop{color:#a00;font-weight:bold}figure{margin:1.2em 0}figure img{max-width:100%;display:block}
figcaption{color:#555;font-size:.9em}dt{font-weight:bold}dd{margin:0 0 .4em 1.5em}.small{font-size:.85em;color:#555}
"""

_ERROR_TRAP = """<script>
window.__errors = [];
window.addEventListener('error', function (e) {
  window.__errors.push(String(e.message || e.type) + (e.filename ? ' @ ' + e.filename : ''));
}, true);
(function () {  // console.error counts as an error too
  var orig = console.error;
  console.error = function () { window.__errors.push(Array.prototype.join.call(arguments, ' ')); orig.apply(console, arguments); };
})();
</script>"""

_CHECK = """<script>
window.addEventListener('load', function () {
  var imgs = document.querySelectorAll('figure img');
  var out = document.getElementById('page-check');
  var bad = [];
  for (var i = 0; i < imgs.length; i++) {
    var r = imgs[i].getBoundingClientRect();
    imgs[i].setAttribute('data-rect', [r.left + window.scrollX, r.top + window.scrollY, r.width, r.height].join(','));
    if (!imgs[i].complete || imgs[i].naturalWidth === 0) bad.push(imgs[i].alt);
  }
  out.setAttribute('data-images', String(imgs.length));
  out.setAttribute('data-broken', bad.join(';'));
  out.setAttribute('data-errors', window.__errors.join(' | '));
  out.setAttribute('data-height', String(document.documentElement.scrollHeight));
  out.setAttribute('data-done', '1');
});
</script>"""


def render_html(result, record: dict) -> str:
    """The report page (see the module docstring)."""
    defs = record["metric_definitions"]
    prog, robot = result.program, result.robot
    e = html.escape
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f"<title>pitom run: {e(prog.name)} on {e(robot.name)}</title>", _ERROR_TRAP,
             f"<style>{_STYLE}</style></head><body>"]
    parts.append(f"<h1>{e(prog.name)} on {e(robot.name)}</h1>")
    parts.append(f'<p class="small">program {e(prog.source)} (sha256 {e(prog.digest[:12])}…), pitom '
                 f'{e(record["pitom_version"])}; reproduce with <code>{e(record["command"])}</code></p>')
    stops = [(r, c) for r in result.runs for c in r.cases if not c.completed]
    if stops:
        parts.append('<h2 class="stop">Safety stop</h2><ul>')
        for ri, r in enumerate(result.runs):
            for ci, c in enumerate(r.cases):
                if not c.completed:
                    key = f"runs.{ri}.cases.{ci}.stop.time_s"
                    parts.append(f'<li class="stop">{e(c.scheme.name)} at {e(r.label)}: {e(c.stop_reason)} — '
                                 f'{e(c.stop_message)} (at <span data-key="{key}" data-value="{c.stop_time!r}">'
                                 f"{c.stop_time:.4f}</span> s)</li>")
        parts.append("</ul>")
    # summary
    parts.append("<h2>Summary</h2><table><tr><th>speed</th><th>scheme</th>")
    for k, _ in SUMMARY:
        label, unit = defs[k]["label"], defs[k]["unit"]
        parts.append(f"<th>{e(label)}{f' [{e(unit)}]' if unit else ''}</th>")
    parts.append("<th>pre-filter [ms]</th></tr>")
    for ri, (r, rec) in enumerate(zip(result.runs, record["runs"])):
        for ci, (c, crec) in enumerate(zip(r.cases, rec["cases"])):
            parts.append(f"<tr><td>{e(r.label)}</td><td>{e(c.scheme.name)}"
                         f"{'' if c.completed else ' <span class=stop>(stopped)</span>'}</td>")
            for k, digits in SUMMARY:
                parts.append(_num(crec["metrics"].get(k), digits, f"runs.{ri}.cases.{ci}.metrics.{k}"))
            w = crec["prefilter_ms"]
            parts.append(f"<td>{w[0] + w[1]:.0f} ({w[0]:.0f} + {w[1]:.0f})</td></tr>")
    parts.append("</table>")
    parts.append("<p>Where each scheme's peak path deviation is:</p><ul>")
    for r, rec in zip(result.runs, record["runs"]):
        for c, crec in zip(r.cases, rec["cases"]):
            where = crec["metrics"].get("path_dev_where")
            if where:
                parts.append(f"<li>{e(r.label)}, {e(c.scheme.name)}: {e(where)}</li>")
    parts.append("</ul>")
    # schemes and pre-filter
    parts.append("<h2>Schemes</h2><ul>")
    for name, pf in record["prefilter"].items():
        parts.append(f"<li><b>{e(name)}</b>: {e(record['schemes'][name])}; pre-filter "
                     f"{1e3 * pf['windows_s'][0]:.0f} + {1e3 * pf['windows_s'][1]:.0f} ms")
        if "tried" in pf:
            tried = ", ".join(f"{1e3 * t:.0f} ms → {'stopped' if v is None else f'{v:.3f} mm'}" for t, v in pf["tried"])
            parts.append(f" (found by <code>--prefilter auto</code>: the shortest whose residual vibration is below "
                         f"{pf['threshold_mm']:g} mm at the fastest speed; tried {e(tried)})")
        parts.append("</li>")
    parts.append("</ul>")
    # figures
    parts.append("<h2>Figures</h2>")
    for fid, title, fn, caption in FIGURES:
        data = fn(result)
        parts.append(f'<figure id="fig-{fid}"><h3>{e(title)}</h3><img alt="{e(title)}" '
                     f'src="data:image/png;base64,{data}"><figcaption>{e(caption)}</figcaption></figure>')
    # planning
    parts.append("<h2>Planning</h2><table><tr><th>speed</th><th>segment</th><th>move</th><th>from [s]</th>"
                 "<th>to [s]</th><th>TCP speed, largest planned [mm/s]</th><th>programmed [mm/s]</th>"
                 "<th>dynamics evaluations (DT)</th><th>Jacobian evaluations</th></tr>")
    for ri, rec in enumerate(record["runs"]):
        for si, seg in enumerate(rec["segments"]):
            vmax, vprog = seg["tcp_speed_max_mm_s"], seg["programmed_mm_s"]
            parts.append(f"<tr><td>{e(result.runs[ri].label)}</td><td>{e(seg['kind'])}</td><td>{e(seg['move'])}</td>"
                         f"<td class=num>{seg['t_start_s']:.3f}</td><td class=num>{seg['t_end_s']:.3f}</td>"
                         + _num(vmax, 1, f"runs.{ri}.segments.{si}.tcp_speed_max_mm_s") +
                         f"<td class=num>{'' if vprog is None else f'{vprog:g}'}</td>"
                         f"<td class=num>{'' if seg['dynamics_evaluations'] is None else seg['dynamics_evaluations']}</td>"
                         f"<td class=num>{'' if seg['jacobian_evaluations'] is None else seg['jacobian_evaluations']}</td></tr>")
    parts.append("</table><p>Planning time (the whole program, each speed): " + ", ".join(
        f'{e(result.runs[ri].label)} <span data-key="runs.{ri}.planning_time_s" data-value="{rec["planning_time_s"]!r}">'
        f'{1e3 * rec["planning_time_s"]:.1f}</span> ms' for ri, rec in enumerate(record["runs"]))
        + " (warm: the second of two identical calls; the first, which also loads or compiles the compiled "
        "kernels: " + ", ".join(
            f'<span data-key="runs.{ri}.first_planning_time_s" data-value="{rec["first_planning_time_s"]!r}">'
            f'{1e3 * rec["first_planning_time_s"]:.1f}</span> ms' for ri, rec in enumerate(record["runs"])) + ").</p>")
    events = [(result.runs[ri].label, ev) for ri, rec in enumerate(record["runs"]) for ev in rec["events"]]
    if events:
        parts.append("<p>Planner events:</p><ul>" + "".join(
            f"<li>{e(lab)}: {e(ev['kind'])} at {e(ev['move'])}, t = {ev['t_s']:.3f} s</li>" for lab, ev in events)
            + "</ul>")
    if record["notes"]:
        parts.append("<h2>Notes</h2><ul>" + "".join(f"<li>{e(n)}</li>" for n in record["notes"]) + "</ul>")
    # definitions
    parts.append("<h2>What the numbers mean</h2><dl>")
    for k, d in defs.items():
        label, unit, sentence = d["label"], d["unit"], d["definition"]
        parts.append(f"<dt>{e(label)}{f' [{e(unit)}]' if unit else ''}</dt><dd>{e(sentence)}</dd>")
    parts.append("</dl>")
    parts.append('<p class="small">Notes for the reader of the thesis: the motion is planned by the time-optimal '
                 "TVP (5.2) per segment with the torque limits scaled to "
                 f"{100 * result.options.torque_scale:.0f} %; the pre-filter is a double moving average (4.23); "
                 "the conventional servo is the cascaded PD (Figure 3.5) with the rigid-body feedforward (3.6), the "
                 "proposed one the same PD with the elastic-joint feedforward (4.27) and motor reference (4.29); "
                 "the plant is the elastic-joint model (3.1) at 2.5 kHz with the reference at 500 Hz; the residual "
                 "vibration's period is the lowest locked-motor mode (4.8) at the last target.</p>")
    parts.append('<div id="page-check"></div>')
    parts.append(_CHECK)
    parts.append("</body></html>")
    return "\n".join(parts)


def render_failure_html(record: dict) -> str:
    """The page of a run that failed after its planning stage (the record of ``pitom.job.record.failure_record``):
    the error, and what was planned at each speed (motion time, planning time, segments, planner events)."""
    e = html.escape
    prog, robot = record["program"], record["robot"]
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             f"<title>pitom run: {e(prog['name'])} on {e(robot['name'])} (failed)</title>", _ERROR_TRAP,
             f"<style>{_STYLE}</style></head><body>"]
    parts.append(f"<h1>{e(prog['name'])} on {e(robot['name'])}: the run failed</h1>")
    parts.append(f'<p class="small">program {e(str(prog["source"]))} (sha256 {e(prog["sha256"][:12])}…), pitom '
                 f'{e(record["pitom_version"])}; reproduce with <code>{e(record["command"])}</code></p>')
    parts.append(f'<h2 class="stop">Error</h2><p class="stop" id="error">{e(record["error"])}</p>')
    parts.append("<p>No case was simulated to its end, so there are no metrics and no figures. What was planned "
                 "before the failure:</p>")
    parts.append("<h2>Planning</h2><table><tr><th>speed</th><th>planned motion [s]</th><th>planning time [ms]</th>"
                 "<th>segments</th><th>planner events</th></tr>")
    for ri, rec in enumerate(record["runs"]):
        speed = "program speeds" if rec["speed_mm_s"] is None else f"{rec['speed_mm_s']:g} mm/s"
        parts.append(f"<tr><td>{e(speed)}</td><td class=num data-key=\"runs.{ri}.motion_time_s\" "
                     f"data-value=\"{rec['motion_time_s']!r}\">{rec['motion_time_s']:.3f}</td>"
                     f"<td class=num>{1e3 * rec['planning_time_s']:.1f}</td><td class=num>{len(rec['segments'])}</td>"
                     f"<td>{e(', '.join(sorted({ev['kind'] for ev in rec['events']})) or '–')}</td></tr>")
    parts.append("</table>")
    if record["notes"]:
        parts.append("<h2>Notes</h2><ul>" + "".join(f"<li>{e(n)}</li>" for n in record["notes"]) + "</ul>")
    parts.append('<div id="page-check"></div>')
    parts.append(_CHECK)
    parts.append("</body></html>")
    return "\n".join(parts)


def write_failure_report(record: dict, out_dir) -> Path:
    """Write ``out_dir/index.html`` for a failed run (:func:`render_failure_html`); returns its path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "index.html"
    path.write_text(render_failure_html(record), encoding="utf-8")
    return path


def write_report(result, record: dict, out_dir) -> Path:
    """Write ``out_dir/index.html``; returns its path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "index.html"
    path.write_text(render_html(result, record), encoding="utf-8")
    return path
