#!/usr/bin/python3
"""Render the figures of an `nrlab report` from a JSON spec.

Usage: figures.py SPEC.json OUTDIR | --self-test [KEEP_DIR] | --help

For every figure in SPEC.json this writes OUTDIR/NAME.png (dpi 150, for the
HTML report), OUTDIR/NAME.pdf and OUTDIR/NAME.svg (for papers); a pareto figure
also gets OUTDIR/NAME.front.json.  The whole spec is validated before anything
is written, and every file is written under a temporary name and renamed into
place (os.replace) once complete.  Exit codes: 0 ok, 2 bad spec, 1 self-test
failure.  Standard library, numpy and matplotlib (Agg) only.

Spec:
  {"figures": [{
     "name": "psnr_vs_time",              # [A-Za-z0-9_.-]+, unique
     "kind": "lines" | "scatter" | "pareto",
     "title": "", "xlabel": "", "ylabel": "",
     "xscale": "linear"|"log", "yscale": "linear"|"log",  # default linear
     "width": 6.4, "height": 4.0,         # inches (optional)
     "legend": true|false|"best"|"outside",  # default: best, outside if >6
     "series": [{"label": "...", "x": [..], "y": [..],
                 "yerr": [..],            # optional, band (lines) or bars
                 "xerr": [..],            # optional, scatter/pareto only
                 "labels": [..],          # optional, scatter/pareto only
                 "marker": true}],        # optional, lines only
     "pareto": {"x": "min"|"max", "y": "min"|"max"}}]}   # pareto: required
Values may be null (as C++ JSON writers emit for NaN), NaN or Inf: such points
are dropped with a warning, as are non-positive values on a log axis.
"""
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

PROG = "figures.py"
DPI = 150
FIG_KEYS = {"name", "kind", "title", "xlabel", "ylabel", "xscale", "yscale",
            "width", "height", "legend", "series", "pareto"}
SERIES_KEYS = {"label", "x", "y", "yerr", "xerr", "labels", "marker"}
KINDS = ("lines", "scatter", "pareto")
NAME_RE = re.compile(r"^[A-Za-z0-9_.-]+$")
# Okabe-Ito without black (black is reserved for the Pareto front).
COLORS = ["#0072B2", "#D55E00", "#009E73", "#E69F00", "#CC79A7", "#56B4E9",
          "#F0E442"]
MARKERS = ["o", "s", "^", "D", "v", "P", "X"]
STYLES = ["-", "--", ":", "-."]  # lines: next style once the colours run out


class SpecError(Exception):
    pass


def warn(spec_path, fig, series, msg):
    where = f"figure '{fig}'" + (f" series '{series}'" if series is not None else "")
    print(f"{PROG}: warning: {spec_path}: {where}: {msg}", file=sys.stderr)


# ----------------------------------------------------------------- validation
def _is_num(v):
    return v is None or (isinstance(v, (int, float)) and not isinstance(v, bool))


def _check_series(s, kind, n, where):
    if not isinstance(s, dict):
        raise SpecError(f"{where}: must be an object")
    unknown = sorted(set(s) - SERIES_KEYS)
    if unknown:
        raise SpecError(f"{where}: unknown key(s) {', '.join(unknown)}")
    if "label" in s and not isinstance(s["label"], str):
        raise SpecError(f"{where}: 'label' must be a string")
    where = f"series '{s.get('label', f'#{n}')}'"
    for key in ("x", "y"):
        if key not in s:
            raise SpecError(f"{where}: missing '{key}'")
    for key in ("x", "y", "yerr", "xerr"):
        if key in s and not (isinstance(s[key], list) and all(map(_is_num, s[key]))):
            raise SpecError(f"{where}: '{key}' must be a list of numbers")
    for key in ("y", "yerr", "xerr", "labels"):
        if key in s and isinstance(s[key], list) and len(s[key]) != len(s["x"]):
            raise SpecError(f"{where}: '{key}' has {len(s[key])} values but "
                            f"'x' has {len(s['x'])}")
    if "xerr" in s and kind == "lines":
        raise SpecError(f"{where}: 'xerr' is for scatter/pareto only")
    if "labels" in s and (kind == "lines" or not isinstance(s["labels"], list)):
        raise SpecError(f"{where}: 'labels' must be a list (scatter/pareto only)")
    if "marker" in s and (kind != "lines" or not isinstance(s["marker"], bool)):
        raise SpecError(f"{where}: 'marker' must be a bool (lines only)")


def _check_figure(f, i, seen):
    if not isinstance(f, dict):
        raise SpecError(f"figure #{i}: must be an object")
    name = f.get("name")
    label = f"figure '{name}'" if isinstance(name, str) else f"figure #{i}"
    try:
        if not isinstance(name, str) or not NAME_RE.match(name):
            raise SpecError("bad or missing 'name' (want [A-Za-z0-9_.-]+)")
        if name in seen:
            raise SpecError("duplicate name")
        seen.add(name)
        unknown = sorted(set(f) - FIG_KEYS)
        if unknown:
            raise SpecError(f"unknown key(s) {', '.join(unknown)}")
        kind = f.get("kind")
        if kind not in KINDS:
            raise SpecError(f"unknown kind {kind!r} (want {'|'.join(KINDS)})")
        for key in ("title", "xlabel", "ylabel"):
            if not isinstance(f.get(key, ""), str):
                raise SpecError(f"'{key}' must be a string")
        for key in ("xscale", "yscale"):
            if f.get(key, "linear") not in ("linear", "log"):
                raise SpecError(f"'{key}' must be 'linear' or 'log'")
        for key in ("width", "height"):
            v = f.get(key, 1.0)
            if not _is_num(v) or v is None or not 0.5 <= v <= 50:
                raise SpecError(f"'{key}' must be a number of inches in [0.5, 50]")
        if f.get("legend", True) not in (True, False, "best", "outside"):
            raise SpecError("'legend' must be true, false, 'best' or 'outside'")
        if not isinstance(f.get("series"), list):
            raise SpecError("'series' must be a list")
        for n, s in enumerate(f["series"]):
            _check_series(s, kind, n, f"series #{n}")
        p = f.get("pareto")
        if kind == "pareto":
            if (not isinstance(p, dict) or set(p) != {"x", "y"}
                    or not {p["x"], p["y"]} <= {"min", "max"}):
                raise SpecError("'pareto' must be {\"x\": \"min\"|\"max\", "
                                "\"y\": \"min\"|\"max\"}")
        elif p is not None:
            raise SpecError("'pareto' is only valid for kind 'pareto'")
    except SpecError as e:
        raise SpecError(f"{label}: {e}") from None


def load_spec(path):
    try:
        with open(path, encoding="utf-8") as fh:
            spec = json.load(fh)
    except OSError as e:
        raise SpecError(f"cannot read: {e.strerror}") from None
    except (ValueError, UnicodeDecodeError) as e:
        raise SpecError(f"invalid JSON: {e}") from None
    if not isinstance(spec, dict) or not isinstance(spec.get("figures"), list):
        raise SpecError("top level must be an object with a 'figures' list")
    if set(spec) - {"figures"}:
        raise SpecError(f"unknown top-level key(s) {', '.join(sorted(set(spec) - {'figures'}))}")
    seen = set()
    for i, f in enumerate(spec["figures"]):
        _check_figure(f, i, seen)
    return spec


# ----------------------------------------------------------------- data
def clean_series(spec_path, fig, s):
    """Return (index, x, y, xerr, yerr, labels) with bad points dropped."""
    import numpy as np
    arr = lambda key: np.array([np.nan if v is None else v for v in s[key]], float)
    x, y = arr("x"), arr("y")
    xerr = arr("xerr") if "xerr" in s else None
    yerr = arr("yerr") if "yerr" in s else None
    ok = np.isfinite(x) & np.isfinite(y)
    for e in (xerr, yerr):
        if e is not None:
            ok &= np.isfinite(e)
    name = s.get("label", "")
    if (~ok).any():
        warn(spec_path, fig["name"], name, f"dropped {int((~ok).sum())} non-finite point(s)")
    for axis, v in (("x", x), ("y", y)):
        if fig.get(axis + "scale") == "log":
            bad = ok & ~(v > 0)
            if bad.any():
                warn(spec_path, fig["name"], name, f"dropped {int(bad.sum())} "
                     f"non-positive point(s) on log {axis} axis")
                ok &= ~bad
    idx = np.nonzero(ok)[0]
    labels = [str(s["labels"][i]) for i in idx] if "labels" in s else None
    pick = lambda a: None if a is None else a[idx]
    return idx, x[idx], y[idx], pick(xerr), pick(yerr), labels


def pareto_front(points, xdir, ydir):
    """Non-dominated points of [(x, y, payload)]; sorted by x ascending."""
    sx = 1 if xdir == "min" else -1
    sy = 1 if ydir == "min" else -1
    best, front = math.inf, []
    for p in sorted(points, key=lambda p: (sx * p[0], sy * p[1])):
        if sy * p[1] < best:
            best = sy * p[1]
            front.append(p)
    return sorted(front, key=lambda p: p[0])


# ----------------------------------------------------------------- rendering
def _atomic_write(outdir, filename, write):
    fd, tmp = tempfile.mkstemp(dir=outdir, prefix=f".{filename}.", suffix=".tmp")
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, os.path.join(outdir, filename))
    except BaseException:
        os.unlink(tmp)
        raise


def render_figure(spec_path, fig, outdir):
    import matplotlib.pyplot as plt
    kind = fig["kind"]
    mpl_fig, ax = plt.subplots(figsize=(fig.get("width", 6.4), fig.get("height", 4.0)))
    points, n_points = [], 0
    for n, s in enumerate(fig["series"]):
        idx, x, y, xerr, yerr, labels = clean_series(spec_path, fig, s)
        n_points += len(x)
        c, m = COLORS[n % len(COLORS)], MARKERS[n % len(MARKERS)]
        label = s.get("label", f"series {n}")
        if kind == "lines":
            ax.plot(x, y, color=c, label=label, lw=1.6, ls=STYLES[n // len(COLORS) % 4],
                    marker=m if s.get("marker") else None, ms=4)
            if yerr is not None:
                ax.fill_between(x, y - yerr, y + yerr, color=c, alpha=0.2, lw=0)
        else:
            ax.errorbar(x, y, xerr=xerr, yerr=yerr, fmt=m, color=c, ms=5,
                        capsize=2, elinewidth=0.8, label=label, alpha=0.9)
        for xi, yi, t in zip(x, y, labels or []):
            ax.annotate(t, (xi, yi), xytext=(3, 3), textcoords="offset points",
                        fontsize=7)
        points += [(float(a), float(b), (label, int(i))) for a, b, i in zip(x, y, idx)]
    front = []
    if kind == "pareto":
        front = pareto_front(points, fig["pareto"]["x"], fig["pareto"]["y"])
        if front:
            ax.step([p[0] for p in front], [p[1] for p in front], color="k",
                    lw=1.2, where="post" if fig["pareto"]["x"] == "min" else "pre",
                    marker="o", ms=9, mfc="none", mew=1.2, label="Pareto front",
                    zorder=3)
    if n_points == 0:
        warn(spec_path, fig["name"], None, "no data to plot")
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center",
                va="center", fontsize=14, color="0.4")
    ax.set_xscale(fig.get("xscale", "linear"))
    ax.set_yscale(fig.get("yscale", "linear"))
    ax.set_title(fig.get("title", ""))
    ax.set_xlabel(fig.get("xlabel", ""))
    ax.set_ylabel(fig.get("ylabel", ""))
    ax.grid(True, which="major", alpha=0.35)
    handles, labels = ax.get_legend_handles_labels()
    order = sorted(range(len(labels)), key=lambda i: labels[i] == "Pareto front")
    handles, labels = [handles[i] for i in order], [labels[i] for i in order]
    mode = fig.get("legend", True)
    if mode is True:
        mode = "outside" if len(handles) > 6 else "best"
    if handles and mode == "best":
        ax.legend(handles, labels, loc="best", framealpha=0.85)
    elif handles and mode == "outside":
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1),
                  borderaxespad=0)
    mpl_fig.tight_layout()
    name = fig["name"]
    for ext in ("png", "pdf", "svg"):
        _atomic_write(outdir, f"{name}.{ext}", lambda p, ext=ext: mpl_fig.savefig(
            p, format=ext, dpi=DPI, metadata={"png": {}, "pdf": {"CreationDate": None},
                                               "svg": {"Date": None}}[ext]))
    plt.close(mpl_fig)
    if kind == "pareto":
        data = [{"series": p[2][0], "index": p[2][1], "x": p[0], "y": p[1]} for p in front]
        def write_json(path):
            with open(path, "w", encoding="utf-8") as fh:
                json.dump(data, fh, indent=1)
                fh.write("\n")
        _atomic_write(outdir, f"{name}.front.json", write_json)


def render(spec_path, spec, outdir):
    if "MPLCONFIGDIR" not in os.environ and not os.access(os.path.expanduser("~"), os.W_OK):
        os.environ["MPLCONFIGDIR"] = tempfile.mkdtemp(prefix="mplconfig-")
    import matplotlib
    matplotlib.use("Agg")
    matplotlib.rcParams.update({
        "font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10,
        "legend.fontsize": 8.5, "xtick.labelsize": 9, "ytick.labelsize": 9,
        "pdf.fonttype": 42, "svg.hashsalt": "nrlab", "axes.axisbelow": True})
    os.makedirs(outdir, exist_ok=True)
    for fig in spec["figures"]:
        render_figure(spec_path, fig, outdir)


# ----------------------------------------------------------------- self-test
def self_test(keep_dir=None):
    """Render a spec covering every kind and check bad specs; keep_dir keeps PNGs."""
    import numpy as np
    from matplotlib import image
    t0, failures = time.time(), []
    check = lambda ok, msg: ok or failures.append(msg)
    px = [1, 2, 3, 4, 2.5]
    py = [5, 4, 6, 6.5, 3]
    pser = [{"label": "A", "x": px[:3], "y": py[:3]},
            {"label": "B", "x": [4, float("nan"), 2.5], "y": [6.5, 1, 3]}]
    t = list(np.linspace(1, 100, 20))
    good = {"figures": [
        {"name": "lines_band", "kind": "lines", "title": "PSNR vs time",
         "xlabel": "training time [s]", "ylabel": "PSNR [dB]", "series": [
             {"label": f"levels={k}", "x": t, "y": [20 + k * math.log(v) for v in t],
              "yerr": [0.5 + 0.1 * k] * 20, "marker": k == 8} for k in (4, 8, 16)]},
        {"name": "lines_log", "kind": "lines", "xscale": "log", "yscale": "log",
         "width": 3.5, "height": 2.5, "xlabel": "step", "ylabel": "loss", "series": [
             {"label": "bad", "x": [0, 1, 10, 100, 1000], "y": [1, 0.5, -1, None, 0.01]}]},
        {"name": "scatter_err", "kind": "scatter", "xlabel": "params", "ylabel": "ms",
         "xscale": "log", "series": [{"label": "runs", "x": [1e3, 1e4, 1e5],
                                      "y": [1.0, 2.0, 4.0], "xerr": [1e2, 1e3, 1e4],
                                      "yerr": [0.1, 0.3, 0.2], "labels": ["a", "b", "c"]}]},
        {"name": "pareto_minmax", "kind": "pareto", "xlabel": "time [s]",
         "ylabel": "PSNR [dB]", "pareto": {"x": "min", "y": "max"}, "series": pser},
        {"name": "pareto_maxmin", "kind": "pareto", "xlabel": "fps", "ylabel": "MB",
         "pareto": {"x": "max", "y": "min"}, "series": pser},
        {"name": "empty", "kind": "scatter", "title": "nothing", "series": []},
        {"name": "all_dropped", "kind": "pareto", "pareto": {"x": "min", "y": "min"},
         "yscale": "log", "series": [{"label": "neg", "x": [1, 2], "y": [-1, 0]}]}]}
    expected_fronts = {
        "pareto_minmax": [("A", 0, 1, 5), ("A", 2, 3, 6), ("B", 0, 4, 6.5)],
        "pareto_maxmin": [("B", 2, 2.5, 3), ("A", 2, 3, 6), ("B", 0, 4, 6.5)],
        "all_dropped": []}
    me = os.path.abspath(__file__)
    run = lambda *a: subprocess.run([sys.executable, me, *a], capture_output=True,
                                    text=True, timeout=120)
    with tempfile.TemporaryDirectory(prefix="figures-selftest-") as tmp:
        spec_path, out = os.path.join(tmp, "good.json"), os.path.join(tmp, "out")
        with open(spec_path, "w") as fh:
            json.dump(good, fh)
        r = run(spec_path, out)
        check(r.returncode == 0, f"good spec: exit {r.returncode}: {r.stderr}")
        for needle in ("'lines_log' series 'bad'", "log x axis", "log y axis",
                       "non-finite", "'empty': no data", "'all_dropped': no data"):
            check(needle in r.stderr, f"good spec: no warning containing {needle!r}")
        for f in good["figures"]:
            for ext in ("png", "pdf", "svg"):
                p = os.path.join(out, f"{f['name']}.{ext}")
                check(os.path.isfile(p) and os.path.getsize(p) > 0, f"missing/empty {p}")
            try:
                h, w = image.imread(os.path.join(out, f["name"] + ".png")).shape[:2]
                want = (round(f.get("height", 4.0) * DPI), round(f.get("width", 6.4) * DPI))
                check((h, w) == want, f"{f['name']}.png is {w}x{h}, want {want[1]}x{want[0]}")
            except Exception as e:  # noqa: BLE001 - report any decode failure
                failures.append(f"{f['name']}.png does not decode: {e}")
        for name, want in expected_fronts.items():
            try:
                with open(os.path.join(out, name + ".front.json")) as fh:
                    got = [(d["series"], d["index"], d["x"], d["y"]) for d in json.load(fh)]
                check(got == want, f"{name}.front.json: got {got}, want {want}")
            except (OSError, ValueError, KeyError) as e:
                failures.append(f"{name}.front.json unreadable: {e}")
        check(not [n for n in os.listdir(out) if n.endswith(".tmp")], "temp files left")
        if keep_dir and os.path.isdir(out):
            os.makedirs(keep_dir, exist_ok=True)
            for n in os.listdir(out):
                with open(os.path.join(out, n), "rb") as a, \
                        open(os.path.join(keep_dir, n), "wb") as b:
                    b.write(a.read())
        ok_fig = {"name": "ok", "kind": "lines", "series": [{"x": [1], "y": [1]}]}
        bad_fig = lambda **kw: {"figures": [ok_fig, {**ok_fig, "name": "bad", **kw}]}
        ser = lambda **kw: [{"label": "s", "x": [1, 2], "y": [1, 2], **kw}]
        bad_cases = {
            "missing file": None, "invalid JSON": "{not json",
            "unknown kind": bad_fig(kind="bars"),
            "missing x": bad_fig(series=[{"y": [1]}]),
            "missing y": bad_fig(series=[{"x": [1]}]),
            "length mismatch": bad_fig(series=ser(y=[1, 2, 3])),
            "bad name": bad_fig(name="a/b"),
            "duplicate name": bad_fig(name="ok"),
            "unknown figure key": bad_fig(colour="red"),
            "unknown series key": bad_fig(series=ser(color="red")),
            "xerr on lines": bad_fig(series=ser(xerr=[1, 1])),
            "pareto without directions": bad_fig(kind="pareto"),
            "non-numeric y": bad_fig(series=ser(y=[1, "2"])),
        }
        for case, content in bad_cases.items():
            sp, od = os.path.join(tmp, "bad.json"), os.path.join(tmp, "bad_out")
            if os.path.exists(sp):
                os.unlink(sp)
            if content is not None:
                with open(sp, "w") as fh:
                    fh.write(content if isinstance(content, str) else json.dumps(content))
            r = run(sp, od)
            check(r.returncode == 2, f"{case}: exit {r.returncode}, want 2")
            check(r.stderr.startswith(f"{PROG}: {sp}: "), f"{case}: stderr {r.stderr!r}")
            if isinstance(content, dict):
                bad_name = content["figures"][1]["name"]
                check(f"figure '{bad_name}'" in r.stderr, f"{case}: stderr {r.stderr!r}")
            check(not os.path.exists(od) or not os.listdir(od), f"{case}: files written")
    if failures:
        print(f"{PROG}: self-test FAILED:\n  " + "\n  ".join(failures), file=sys.stderr)
        return 1
    print(f"{PROG}: self-test passed ({time.time() - t0:.1f} s)")
    return 0


def main(argv):
    if len(argv) == 1 and argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0
    if argv[:1] == ["--self-test"] and len(argv) <= 2:
        return self_test(*argv[1:])
    if len(argv) != 2 or argv[0].startswith("-"):
        print(f"usage: {PROG} SPEC.json OUTDIR | --self-test [KEEP_DIR] | --help", file=sys.stderr)
        return 2
    spec_path, outdir = argv
    try:
        spec = load_spec(spec_path)
    except SpecError as e:
        print(f"{PROG}: {spec_path}: {e}", file=sys.stderr)
        return 2
    render(spec_path, spec, outdir)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
