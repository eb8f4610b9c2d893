"""Render a run offscreen to an MP4 video, with a poster PNG and a JSON record.

The picture: the robot, the target path on the floor, the traces of P (orange) and Q (blue)
so far, a translucent ghost of the slip-free analytic robot at the same time, a sphere at
each wheel contact (green: rolls, red: slips, grey: off the ground) and the time, speed,
hitch and steering angles, largest slip speed and friction. Frames are the MuJoCo state at
t_k = k / fps of simulated time, whatever the physics step. --montage-friction runs the
scenario at several ground frictions and tiles the runs in one video.

--engine picks the plants (default mujoco): a MuJoCo run is drawn from its live state, a run
of any other engine (analytic, tyre) as the MuJoCo model of the same robot posed from its
trajectory (pose, hitch, gear, wheel spins), with the same overlays; the contact spheres and
the slip only where the engine has contacts. Two engines or more: one panel per engine side
by side, each labelled with its engine (with --montage-friction: every engine at every
friction, friction by friction).

--trailers N draws a train of N trailers in all (1: the robot and its own trailer): the
scenario's further trailers (a scenario file's [[trailers]]) cut to N - 1 or extended by
copies of the robot's own trailer, on the engines that run trains (analytic, mujoco). Each
trailer's axle midpoint Q_k leaves a trace in a colour of its own, named Q0, Q1, ... in the
legend, and the text gives every hitch's angles (docs/outputs.md, "Videos of a train").

Writes OUT (default runs/videos/SCENARIO-CAMERA[-montage][-ENGINES].mp4, the engines named
unless mujoco alone; git-ignored), the poster (the last frame, with the full traces; default
OUT with .png) and OUT with .json (options, engines, scenario, run statuses, versions).
Every path is checked before the first frame: OUT must end in .mp4 and the poster in .png,
neither may be a folder, and their folders must be writable. The three files are written
all or none (a failed write, a full disk, removes the others). Exits 1 when a run failed
(diverged, error, timeout: its video shows it so far).
Offscreen rendering uses MUJOCO_GL (default here: egl, which also runs on Mesa's llvmpipe).

Examples:
  ttwr-mj render --scenario circle --duration 20
  ttwr-mj render --scenario circle --montage-friction 1.0,0.05,0.04,0.03 \\
      --width 320 --height 240
  ttwr-mj render --scenario cycloid --engine mujoco tyre --width 320 --height 240
  ttwr-mj render --scenario cycloid --trailers 3 --engine mujoco analytic
"""

from __future__ import annotations

import argparse
import sys
import time

from ttwr_mj.cli.args import (
    RUNS,
    add_scenario_arguments,
    add_video_arguments,
    frictions_from_args,
    scenario_from_args,
)
from ttwr_mj.core.trajectory import FAILURES
from ttwr_mj.jobs.files import atomic_write_json, check_file
from ttwr_mj.output import encode, video
from ttwr_mj.sim.engines import MUJOCO, names
from ttwr_mj.sim.provenance import provenance
from ttwr_mj.studies.videos import render_runs

#: What a render writes, by suffix: the video, its poster and its record.
VIDEO, POSTER, RECORD = SUFFIXES = (".mp4", ".png", ".json")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--engine", nargs="+", choices=names(), default=[MUJOCO.name],
                        metavar="ENGINE",
                        help=f"the plants to run, one panel each ({', '.join(names())}; "
                             "default mujoco): another engine's run poses the MuJoCo model")
    add_scenario_arguments(parser, engine=False, trailers=True)
    add_video_arguments(parser)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    engines = list(dict.fromkeys(args.engine))  # each once, in the order given
    scenario = scenario_from_args(args, parser, MUJOCO.name)  # the model every panel draws
    for engine in engines:
        scenario_from_args(args, parser, engine)
    frictions = frictions_from_args(args, parser, scenario)
    montage = args.montage_friction is not None
    named = "" if engines == [MUJOCO.name] else "-" + "-".join(engines)
    out = args.out or RUNS / "videos" / (
        f"{scenario.name}-{args.camera}{'-montage' if montage else ''}{named}{VIDEO}")
    out = check_file(out, f"--out {out}", VIDEO)
    poster = check_file(args.poster or out.with_suffix(POSTER),
                        f"--poster {args.poster or out.with_suffix(POSTER)}", POSTER)
    record = check_file(out.with_suffix(RECORD), f"the record {out.with_suffix(RECORD)}",
                        RECORD)
    start = time.perf_counter()
    try:
        runs, last = render_runs(
            scenario, out, engines=engines, frictions=frictions, camera=args.camera,
            width=args.width, height=args.height, fps=args.fps, quality=args.quality,
            t_end=args.duration)
    except video.GLUnavailableError as exc:
        print(f"ttwr-mj render: error: {exc}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - start
    recordings = [r.recording for r in runs]
    try:  # the three files or none: a failed write (a full disk) removes the others
        encode.write_image(poster, last)
        frames = max(len(r) for r in recordings)
        atomic_write_json(record, {
            "video": out.name, "poster": poster.name, "frames": frames, "fps": args.fps,
            "frame_size": [int(last.shape[1]), int(last.shape[0])], "camera": args.camera,
            "quality": args.quality, "duration_s": args.duration,
            "slip_threshold_m_per_s": video.slip_threshold(), "engines": engines,
            "runs": [{"friction": r.friction, "frames": len(r), "status": str(r.status),
                      "message": r.message} for r in recordings],
            "scenario": scenario.describe(), "provenance": provenance(args.command_line),
        })
    except OSError:
        for path in (out, poster):
            path.unlink(missing_ok=True)
        raise
    for r in runs:
        rec, end = r.recording, f": {r.recording.message}" if r.recording.message else ""
        engine = f"{r.engine}, " if len(engines) > 1 else ""
        print(f"{engine}friction {rec.friction:g}: {len(rec)} frames, status {rec.status}{end}")
    print(f"wrote {out} ({frames} frames, {out.stat().st_size / 1e6:.2f} MB) and {poster} "
          f"in {wall:.1f} s")
    return 1 if any(r.status in FAILURES for r in recordings) else 0
