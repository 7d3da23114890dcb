#!/usr/bin/env python3
"""Scenario table: every synthetic scenario solved with and without each flag.

For each scenario of `pupiltrack synth --help` this script generates the shot
(`pupiltrack synth --scenario S -o DIR --seed N [--frames F]`), solves it with the
default settings and with each ablation flag (`pupiltrack solve DIR -o OUT [flag] -q`),
scores each solve with `pupiltrack eval DIR OUT -o eval.json -q` (docs/eval.md) and
prints a markdown table with the accuracy figures of issue 5 section 4 and, per row,
the issue's target for that row and whether it is met.

Targets (issue 5, section 4; generator default noise):
  default solve, every scenario: inlier reprojection RMS within 15% of the track noise
    sigma (truth/params.json tracks.sigma_px); the rotations' shape (RMSE after the
    best constant rotation, eval.json rotation_shape_rmse_deg) <= 0.02 deg and the
    gravity (tilt) error within 3 reported tilt sigmas (report.json
    gravity_tilt.sigma_deg): issue 17's settled rotation targets, which replace issue
    5's rotation RMSE <= 0.02 deg (the yaw is a gauge and the tilt cannot be told from
    the horizontal accelerometer bias; the rotation RMSE after the position yaw stays
    in the table as information); scale and
    time-offset errors within 3 reported sigmas, accel/gyro turn-on bias errors within
    3 reported sigmas (report.json biases.*_first vs truth/params.json imu.*.bias_initial);
  position RMSE <= 2 mm (handheld, focus_pull), <= 5 mm (nodal_pan), <= 0.15% of the
    distance travelled (dolly, crane_repeat; not crane_long, issue 17); time offset within 0.5 ms (handheld);
  low_texture default: rotation (after the best constant rotation, as above) <= 0.05 deg
    and position <= 1 cm on every frame of the sparse stretch (frames whose tracks.csv count is below a tenth of the busiest
    frame's);
  focus_pull --no-pupil-shift / --fixed-focus: the default position RMSE at most half
    of that row's;
  low_texture --no-imu: reported as degraded (a frame not solved, or a report.json
    warning about few tracks / degraded / unsolved frames).
Other ablation rows have no target ("-").

Errors of a single run (non-zero exit, timeout, missing output) are shown in the table
and do not stop the script. Progress goes to stderr; the table to stdout (and to
--out-md with a header: date, command, repository commit, binary).
Python 3 standard library only; Linux (peak memory from wait4's ru_maxrss).
"""

import argparse
import datetime
import json
import math
import os
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_FLAGS = ["default", "--no-imu", "--no-pupil-shift", "--fixed-focus"]
LONG_SCENARIOS = {"crane_long", "crane_repeat"}  # skipped unless named in --scenarios
PATH_RELATIVE = {"dolly", "crane_long", "crane_repeat"}  # position as % of distance travelled
# The 0.15 %-of-path target: not crane_long, whose path is stretched over its
# 2000 frames (1/16 of a 500-frame move's accelerations; issue 17 restates its
# target as scale and position errors within 3 reported sigmas).
PATH_TARGET = {"dolly", "crane_repeat"}
POSITION_TARGET_M = {"handheld": 0.002, "focus_pull": 0.002, "nodal_pan": 0.005}
PATH_TARGET_FRACTION = 0.0015
ROTATION_TARGET_DEG = 0.02
REPROJ_TOLERANCE = 0.15
TD_TARGET_S = {"handheld": 0.5e-3}
SIGMA_K = 3.0
SPARSE_ROT_DEG = 0.05
SPARSE_POS_M = 0.01
ABLATION_FACTOR = 2.0
DEGRADED_WORDS = ("degrad", "few track", "sparse", "unsolved", "not solved",
                  "cannot be solved", "weak", "too few")


def log(msg):
    print(msg, file=sys.stderr, flush=True)


def run(cmd, timeout, log_path=None):
    """Runs cmd; returns (exit code or None on timeout, wall s, peak RSS MB, stderr)."""
    err = open(log_path, "w+") if log_path else tempfile.TemporaryFile("w+")
    start = time.monotonic()
    try:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err,
                                start_new_session=True)
    except OSError as e:
        err.close()
        return (-1, 0.0, None, "cannot run %s: %s" % (cmd[0], e))
    status, rusage = None, None
    while True:
        pid, st, ru = os.wait4(proc.pid, os.WNOHANG)
        if pid == proc.pid:
            status, rusage = st, ru
            break
        if timeout and time.monotonic() - start > timeout:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.wait4(proc.pid, 0)
            break
        time.sleep(0.05)
    wall = time.monotonic() - start
    proc.returncode = 0  # reaped by wait4; keep Popen from waiting again
    err.seek(0)
    text = err.read()
    err.close()
    if status is None:
        return (None, wall, None, text)
    code = os.waitstatus_to_exitcode(status)
    return (code, wall, rusage.ru_maxrss / 1024.0, text)


def last_line(text):
    lines = [l.strip() for l in text.strip().splitlines() if l.strip()]
    return lines[-1] if lines else ""


def md_escape(text, limit=90):
    text = text.replace("|", "\\|").replace("\n", " ")
    return text if len(text) <= limit else text[:limit - 3] + "..."


def scenarios_from_help(exe):
    out = subprocess.run([exe, "synth", "--help"], capture_output=True, text=True)
    if out.returncode != 0:
        sys.exit("scenario_table: %s synth --help failed: %s" % (exe, out.stderr.strip()))
    names, inside = [], False
    for line in out.stdout.splitlines():
        if line.startswith("Scenarios:"):
            inside = True
            continue
        if inside:
            m = re.match(r"^\s+([a-z0-9_]+):", line)
            if not m:
                break
            names.append(m.group(1))
    if not names:
        sys.exit("scenario_table: no 'Scenarios:' list in %s synth --help" % exe)
    return names


def track_counts(shot):
    counts = {}
    path = os.path.join(shot, "tracks.csv")
    with open(path) as f:
        header = f.readline().strip().split(",")
        col = header.index("frame")
        for line in f:
            if line.strip():
                frame = int(line.split(",")[col])
                counts[frame] = counts.get(frame, 0) + 1
    return counts


def sparse_frames(shot):
    counts = track_counts(shot)
    if not counts:
        return set()
    busiest = max(counts.values())
    return {f for f, n in counts.items() if n < 0.1 * busiest}


def has_nonfinite(path):
    if not os.path.exists(path):
        return False
    with open(path) as f:
        for line in f:
            low = line.lower()
            if "nan" in low or "inf" in low:
                return True
    return False


def fmt(x, digits):
    if x is None:
        return "-"
    if isinstance(x, float) and not math.isfinite(x):
        return "**%s**" % x
    return "%.*f" % (digits, x)


_SOLVE_HELP = {}


def solve_help(args):
    """`pupiltrack solve --help` of the binary (cached)."""
    if args.pupiltrack not in _SOLVE_HELP:
        p = subprocess.run([args.pupiltrack, "solve", "--help"], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, universal_newlines=True)
        _SOLVE_HELP[args.pupiltrack] = p.stdout
    return _SOLVE_HELP[args.pupiltrack]


def solve_and_score(args, scen, shot, flag, params, sparse):
    """Returns a dict describing one row."""
    tag = "default" if flag == "default" else flag.replace("+", "").replace("--", "_").strip("_")
    out = os.path.join(args.workdir, "%s_%s" % (scen, tag))
    os.makedirs(out, exist_ok=True)
    flags = [] if flag == "default" else flag.split("+")
    # --no-export: the wall time is the solve's (by default solve also writes
    # every export, whose ST maps cost ~0.7 s a frame on a focus pull).
    no_export = ["--no-export"] if "--no-export" in solve_help(args) else []
    cmd = [args.pupiltrack, "solve", shot, "-o", out] + flags + no_export + ["-q"]
    row = {"scenario": scen, "flags": flag, "cmd": cmd}
    run_json = os.path.join(out, "run.json")
    if args.reuse and os.path.exists(run_json):
        with open(run_json) as f:
            code, wall, mem, err = json.load(f)
    else:
        for name in ("camera.csv", "report.json", "eval.json", "run.json"):
            if os.path.exists(os.path.join(out, name)):
                os.remove(os.path.join(out, name))
        code, wall, mem, err = run(cmd, args.timeout, os.path.join(out, "solve.stderr"))
        with open(run_json, "w") as f:
            json.dump([code, wall, mem, err], f)
    row["wall_s"], row["mem_mb"] = wall, mem
    if code is None:
        row["error"] = "solve timed out after %.0f s" % args.timeout
        return row
    # Exit 2 (solved, degraded) and 3 (failed) still write the outputs: the
    # row is scored and carries the verdict (docs/solver.md "Verdict and exit
    # codes"); 1 is an input error, nothing to score.
    if code not in (0, 2, 3):
        row["error"] = "solve exit %d: %s" % (code, last_line(err))
        return row
    row["exit_code"] = code
    try:
        with open(os.path.join(out, "report.json")) as f:
            row["report"] = json.load(f)
    except (OSError, ValueError) as e:
        row["error"] = "report.json unreadable: %s" % e
        return row
    row["nonfinite"] = [n for n in ("camera.csv", "points.csv")
                        if has_nonfinite(os.path.join(out, n))]
    ecmd = [args.pupiltrack, "eval", shot, out, "-o", os.path.join(out, "eval.json"), "-q"]
    code, _, _, err = run(ecmd, args.timeout)
    if code != 0:
        row["error"] = "eval %s: %s" % ("timed out" if code is None else "exit %d" % code,
                                        last_line(err))
        return row
    with open(os.path.join(out, "eval.json")) as f:
        row["eval"] = json.load(f)
    row["params"] = params
    row["sparse"] = sparse
    return row


def consistency(row):
    """Max |error| / reported sigma over scale, td and turn-on biases; (value, parts)."""
    rep, ev, params = row["report"], row["eval"], row["params"]
    parts = {}
    scale_sigma = (rep.get("scale") or {}).get("relative_sigma")
    if ev.get("scale_error") is not None and scale_sigma:
        parts["scale"] = abs(ev["scale_error"]) / scale_sigma
    to = ev.get("time_offset") or {}
    td_sigma = (rep.get("time_offset") or {}).get("sigma_s")
    if to.get("error_s") is not None and td_sigma:
        parts["td"] = abs(to["error_s"]) / td_sigma
    biases = rep.get("biases") or {}
    imu = params.get("imu") or {}
    for sensor, key in (("accel", "accel"), ("gyro", "gyro")):
        est = biases.get("%s_first_%s" % (key, "m_s2" if key == "accel" else "rad_s"))
        sig = biases.get("%s_first_sigma" % key)
        true = (imu.get(sensor) or {}).get("bias_initial")
        if est and sig and true:
            parts["b_" + sensor[0]] = max(abs(e - t) / s for e, t, s in zip(est, true, sig)
                                          if s > 0)
    if not parts:
        return None, parts
    return max(parts.values()), parts


def check(ok):
    return "yes" if ok else "**NO**"


def targets(row, default_row):
    """The issue's target(s) for this row and whether each is met (markdown text)."""
    if "error" in row:
        return "not met (run failed)"
    scen, flag, ev, rep = row["scenario"], row["flags"], row["eval"], row["report"]
    items = []
    if flag == "default":
        sigma = ((row["params"].get("tracks") or {}).get("sigma_px"))
        rms = (rep.get("residuals") or {}).get("rms_px")
        if sigma and rms is not None:
            items.append("RMS within 15%% of %.2g px: %s" %
                         (sigma, check(abs(rms - sigma) <= REPROJ_TOLERANCE * sigma)))
        shape = ev.get("rotation_shape_rmse_deg")
        items.append("rot shape <= %.2f deg: %s" %
                     (ROTATION_TARGET_DEG,
                      check(shape is not None and shape <= ROTATION_TARGET_DEG)))
        grav = ev.get("gravity_rmse_deg")
        tilt_sigma = (rep.get("gravity_tilt") or {}).get("sigma_deg")
        if grav is not None and tilt_sigma:
            items.append("tilt within 3 sigma: %s (%.1f sigma)" %
                         (check(grav <= SIGMA_K * tilt_sigma), grav / tilt_sigma))
        else:
            items.append("tilt within 3 sigma: **NO** (no tilt sigma reported)")
        pos = ev.get("position_rmse_m")
        if scen in POSITION_TARGET_M:
            t = POSITION_TARGET_M[scen]
            items.append("pos <= %g mm: %s" % (t * 1e3, check(pos is not None and pos <= t)))
        elif scen in PATH_TARGET:
            path = ev.get("path_length_m")
            ok = pos is not None and path and pos <= PATH_TARGET_FRACTION * path
            items.append("pos <= %.2f%% of path: %s" % (PATH_TARGET_FRACTION * 100, check(ok)))
        if scen in TD_TARGET_S:
            err = (ev.get("time_offset") or {}).get("error_s")
            items.append("td within %g ms: %s" % (TD_TARGET_S[scen] * 1e3,
                                                 check(err is not None and abs(err) <= TD_TARGET_S[scen])))
        worst, parts = consistency(row)
        if worst is not None:
            worst_name = max(parts, key=parts.get)
            items.append("errors within 3 sigma: %s (max %.1f sigma, %s)" %
                         (check(worst <= SIGMA_K), worst, worst_name))
        if scen == "low_texture":
            frames = [p for p in ev.get("per_frame", []) if p["frame"] in row["sparse"]]
            if frames:
                # The rotation as issue 17 settled it: after the best constant
                # rotation (the yaw gauge and the tilt removed); the position
                # yaw's figure as information.
                yaw_max = max(p["rotation_deg"] for p in frames)
                rmax = max(p.get("rotation_shape_deg", p["rotation_deg"]) for p in frames)
                pmax = max(p["position_m"] for p in frames)
                items.append("sparse stretch (%d frames) rot shape <= %.2f deg: %s (max %.3f; "
                             "%.3f with the position yaw); pos <= 1 cm: %s (max %.1f mm)" %
                             (len(frames), SPARSE_ROT_DEG, check(rmax <= SPARSE_ROT_DEG), rmax,
                              yaw_max, check(pmax <= SPARSE_POS_M), pmax * 1e3))
            else:
                items.append("sparse stretch: no matched frames: **NO**")
    elif scen == "focus_pull" and flag in ("--no-pupil-shift", "--fixed-focus"):
        if default_row is None or "eval" not in default_row:
            items.append("default pos <= half of this: default not available")
        else:
            d = default_row["eval"].get("position_rmse_m")
            here = ev.get("position_rmse_m")
            ok = d is not None and here is not None and d * ABLATION_FACTOR <= here
            items.append("default pos <= half of this: %s (ratio %.2f)" %
                         (check(ok), (here / d) if d else float("nan")))
    elif scen == "low_texture" and flag == "--no-imu":
        fr = rep.get("frames") or {}
        unsolved = (fr.get("total") or 0) - (fr.get("solved") or 0)
        warns = [w for w in rep.get("warnings", [])
                 if any(k in w.lower() for k in DEGRADED_WORDS)]
        if unsolved > 0:
            items.append("reported degraded: yes (%d frames not solved)" % unsolved)
        elif warns:
            items.append("reported degraded: yes (warning: %s)" % md_escape(warns[0], 60))
        else:
            items.append("reported degraded: **NO** (all frames solved, no such warning)")
    if row.get("nonfinite"):
        items.append("**non-finite values in %s**" % ", ".join(row["nonfinite"]))
    return "; ".join(items) if items else "-"


HEADER = ("| scenario | flags | frames solved | reproj RMS px | rot shape deg | rot RMSE deg | "
          "pos RMSE | gravity err deg | scale err % | td err ms | solve wall s | peak MB | "
          "target |")
RULE = "|" + "---|" * 13


def table_row(row, default_row):
    cells = [row["scenario"], row["flags"]]
    if "skip" in row:
        cells += ["skipped: " + row["skip"]] + ["-"] * 10
        return "| " + " | ".join(cells) + " |"
    if "error" in row and "report" not in row:
        cells += ["**failed**: " + md_escape(row["error"])] + ["-"] * 7
        cells += [fmt(row.get("wall_s"), 1), fmt(row.get("mem_mb"), 0), targets(row, default_row)]
        return "| " + " | ".join(cells) + " |"
    rep = row["report"]
    ev = row.get("eval") or {}
    fr = rep.get("frames") or {}
    cells.append("%s/%s" % (fr.get("solved", "?"), fr.get("total", "?")))
    cells.append(fmt((rep.get("residuals") or {}).get("rms_px"), 3))
    if "error" in row:  # eval failed
        cells += ["**eval failed**: " + md_escape(row["error"])] + ["-"] * 5
    else:
        cells.append(fmt(ev.get("rotation_shape_rmse_deg"), 4))
        cells.append(fmt(ev.get("rotation_rmse_deg"), 4))
        pos = ev.get("position_rmse_m")
        path = ev.get("path_length_m")
        if pos is None:
            cells.append("-")
        elif row["scenario"] in PATH_RELATIVE and path:
            cells.append("%.3f%% of %.2f m" % (100.0 * pos / path, path))
        else:
            cells.append("%.2f mm" % (pos * 1e3))
        cells.append(fmt(ev.get("gravity_rmse_deg"), 4))
        vision_only = ((ev.get("alignment") or {}).get("mode", "")).startswith("sim")
        scale = ev.get("scale_error")
        if vision_only:
            cells.append("n/a (similarity)")
        elif scale is None:
            cells.append("n/a (span < 5 cm)")
        else:
            cells.append("%+.3f" % (100.0 * scale))
        err = (ev.get("time_offset") or {}).get("error_s")
        cells.append("-" if err is None else "%+.3f" % (err * 1e3))
    cells.append(fmt(row.get("wall_s"), 1))
    cells.append(fmt(row.get("mem_mb"), 0))
    cells.append(targets(row, default_row))
    return "| " + " | ".join(cells) + " |"


def git_head():
    try:
        out = subprocess.run(["git", "-C", REPO, "rev-parse", "--short", "HEAD"],
                             capture_output=True, text=True)
        return out.stdout.strip() or "unknown"
    except OSError:
        return "unknown"


def main():
    ap = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[1] if "\n\n" in __doc__ else __doc__,
        epilog="Targets and their sources: see the top of this file (issue 5 section 4).",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--pupiltrack", default=os.path.join(REPO, "build", "pupiltrack"),
                    help="pupiltrack binary (default: build/pupiltrack of this repository)")
    ap.add_argument("--scenarios", default=None,
                    help="comma-separated scenarios (default: every scenario of "
                         "`pupiltrack synth --help` except crane_long)")
    ap.add_argument("--seed", type=int, default=1, help="synth seed (default 1)")
    ap.add_argument("--real-take", action="store_true",
                    help="generate real takes (synth's default: rests, bump, 5x IMU noise, "
                         "consumer-MEMS biases); without it the table is of ideal takes "
                         "(synth --ideal-take), as its published figures are")
    ap.add_argument("--frames", type=int, default=None,
                    help="frames per shot (default: each scenario's test size)")
    ap.add_argument("--flags", default=",".join(DEFAULT_FLAGS),
                    help="comma-separated solve variants; 'default' = no flag, several "
                         "flags joined by '+' (default: %(default)s)")
    ap.add_argument("--workdir", default=None,
                    help="folder for shots and solves (default: a new temporary folder, kept)")
    ap.add_argument("--out-md", default=None, help="also write the table with a header here")
    ap.add_argument("--note", action="append", default=[],
                    help="extra line for the --out-md header (repeatable)")
    ap.add_argument("--timeout", type=float, default=600.0,
                    help="seconds per solve (and per eval) before it is killed (default 600)")
    ap.add_argument("--reuse", action="store_true",
                    help="reuse shots and solves already in --workdir (a solve's exit code, "
                         "wall time and memory from its run.json); only eval is rerun")
    args = ap.parse_args()

    args.pupiltrack = os.path.abspath(args.pupiltrack)
    if not os.access(args.pupiltrack, os.X_OK):
        sys.exit("scenario_table: %s: not an executable (build the pupiltrack target or "
                 "give --pupiltrack)" % args.pupiltrack)
    known = scenarios_from_help(args.pupiltrack)
    if args.scenarios:
        scens = [s.strip() for s in args.scenarios.split(",") if s.strip()]
        bad = [s for s in scens if s not in known]
        if bad:
            sys.exit("scenario_table: --scenarios: unknown %s (known: %s)" %
                     (", ".join(bad), ", ".join(known)))
    else:
        scens = [s for s in known if s not in LONG_SCENARIOS]
    flags = [f.strip() for f in args.flags.split(",") if f.strip()]
    if args.workdir is None:
        args.workdir = tempfile.mkdtemp(prefix="scenario_table_")
    os.makedirs(args.workdir, exist_ok=True)
    log("scenario_table: work folder %s" % args.workdir)

    rows = []
    n_runs = len(scens) * len(flags)
    k = 0
    for scen in scens:
        shot = os.path.join(args.workdir, scen)
        cmd = [args.pupiltrack, "synth", "--scenario", scen, "-o", shot,
               "--seed", str(args.seed), "-q"]
        if not args.real_take:
            cmd += ["--ideal-take"]
        if args.frames:
            cmd += ["--frames", str(args.frames)]
        log("[%s] generating: %s" % (scen, " ".join(shlex.quote(c) for c in cmd)))
        if args.reuse and os.path.exists(os.path.join(shot, "truth", "params.json")):
            code, err = 0, ""
        else:
            code, _, _, err = run(cmd, args.timeout)
        if code != 0:
            why = "timed out" if code is None else "exit %d: %s" % (code, last_line(err))
            rows.append({"scenario": scen, "flags": "(all)", "error": "synth " + why})
            k += len(flags)
            continue
        if not os.path.exists(os.path.join(shot, "tracks.csv")) and \
                not os.path.isdir(os.path.join(shot, "images")):
            rows.append({"scenario": scen, "flags": "(all)",
                         "skip": "no tracks.csv nor images/ (no scene: the solve does not apply)"})
            log("[%s] skipped: no tracks.csv nor images/" % scen)
            k += len(flags)
            continue
        with open(os.path.join(shot, "truth", "params.json")) as f:
            params = json.load(f)
        sparse = sparse_frames(shot)
        for flag in flags:
            k += 1
            log("[%d/%d] %s %s: solving..." % (k, n_runs, scen, flag))
            row = solve_and_score(args, scen, shot, flag, params, sparse)
            if "error" in row:
                log("[%d/%d] %s %s: %s" % (k, n_runs, scen, flag, row["error"]))
            else:
                ev = row["eval"]
                log("[%d/%d] %s %s: %.1f s, rot shape %.4f deg, rot %.4f deg, pos %.2f mm" %
                    (k, n_runs, scen, flag, row["wall_s"], ev["rotation_shape_rmse_deg"],
                     ev["rotation_rmse_deg"], ev["position_rmse_m"] * 1e3))
            rows.append(row)

    lines = [HEADER, RULE]
    for row in rows:
        default_row = next((r for r in rows if r["scenario"] == row["scenario"]
                            and r["flags"] == "default"), None)
        lines.append(table_row(row, default_row))
    table = "\n".join(lines)
    print(table)
    if args.out_md:
        now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
        head = ["# Scenario table: every synthetic scenario with and without each flag", "",
                "- date: %s" % now,
                "- command: `%s`" % " ".join(shlex.quote(a) for a in sys.argv),
                "- repository HEAD when run: %s; binary %s" % (git_head(), args.pupiltrack),
                "- seed %d, frames: %s" % (args.seed, args.frames or "each scenario's default")]
        head += ["- %s" % n for n in args.note]
        head += ["",
                 "Columns: frames solved / total (report.json); inlier reprojection RMS per "
                 "axis (report.json residuals.rms_px); the rotations' shape (RMSE after "
                 "the best constant rotation); rotation, position (yaw + translation "
                 "aligned; similarity for --no-imu), gravity RMSE, scale error and td error "
                 "from `pupiltrack eval` (docs/eval.md); position as % of the distance "
                 "travelled for dolly, crane_long and crane_repeat; solve wall time and peak RSS of the "
                 "solve process measured by this script. Target: issue 5 section 4 for that "
                 "row, its rotation target as issue 17 settled it (rotation shape <= 0.02 "
                 "deg, tilt within 3 reported sigmas; the rot RMSE column is information; "
                 "see scripts/scenario_table.py); \"-\": the issue sets no target "
                 "for that row.", "", table, ""]
        with open(args.out_md, "w") as f:
            f.write("\n".join(head))
        log("scenario_table: wrote %s" % args.out_md)


if __name__ == "__main__":
    main()
