"""Render a MuJoCo run offscreen to an MP4 video, with a poster PNG and a JSON record.

The picture: the robot, the target path on the floor, the traces of P (orange) and Q (blue)
so far, a translucent ghost of the slip-free analytic robot at the same time, a sphere at
each wheel contact (green: rolls, red: slips, grey: off the ground) and the time, speed,
hitch and steering angles, largest slip speed and friction. Frames are the MuJoCo state at
t_k = k / fps of simulated time, whatever the physics step. --montage-friction runs the
scenario at several ground frictions and tiles the runs in one video.

Writes OUT (default results/videos/SCENARIO-CAMERA[-montage].mp4), the poster (the last
frame, with the full traces) and OUT with .json (options, scenario, run statuses, versions).
Offscreen rendering uses MUJOCO_GL (default here: egl, which also runs on Mesa's llvmpipe).

Examples:
  python scripts/render.py --scenario circle --duration 20
  python scripts/render.py --scenario circle --montage-friction 1.0,0.05,0.04,0.03 \\
      --width 320 --height 240
"""

from __future__ import annotations

import argparse
import os
import sys
import time


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported
    try:
        import mujoco  # noqa: F401 (loads the OpenGL backend that MUJOCO_GL names)
    except Exception as exc:  # an unusable MUJOCO_GL fails inside mujoco's import
        print(f"render.py: error: mujoco cannot load the OpenGL backend "
              f"MUJOCO_GL={os.environ['MUJOCO_GL']!r} ({type(exc).__name__}: {exc}); use "
              "MUJOCO_GL=egl or osmesa", file=sys.stderr)
        return 1
    import mediapy

    from ttwr_mj import render
    from ttwr_mj.cli import RESULTS, add_scenario_arguments, scenario_from_args
    from ttwr_mj.io import atomic_write_json
    from ttwr_mj.simulate import versions

    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_scenario_arguments(parser, engine=False)
    render.add_video_arguments(parser)
    args = parser.parse_args(argv)
    scenario = scenario_from_args(args, parser)
    frictions = render.frictions_from_args(args, parser, scenario)
    montage = args.montage_friction is not None
    out = args.out or RESULTS / "videos" / (
        f"{scenario.name}-{args.camera}{'-montage' if montage else ''}.mp4")
    poster = args.poster or out.with_suffix(".png")

    start = time.perf_counter()
    try:
        recordings, last = render.render_frictions(
            scenario, frictions, out, camera=args.camera, width=args.width, height=args.height,
            fps=args.fps, quality=args.quality, t_end=args.duration)
    except render.GLUnavailableError as exc:
        print(f"render.py: error: {exc}", file=sys.stderr)
        return 1
    wall = time.perf_counter() - start
    poster.parent.mkdir(parents=True, exist_ok=True)
    mediapy.write_image(poster, last)
    frames = max(len(r) for r in recordings)
    atomic_write_json(out.with_suffix(".json"), {
        "video": out.name, "poster": poster.name, "frames": frames, "fps": args.fps,
        "frame_size": [int(last.shape[1]), int(last.shape[0])], "camera": args.camera,
        "quality": args.quality, "duration_s": args.duration,
        "slip_threshold_m_per_s": render.slip_threshold(recordings[0].model),
        "runs": [{"friction": r.friction, "frames": len(r), "status": str(r.status),
                  "message": r.message} for r in recordings],
        "scenario": scenario.describe(), "versions": versions(),
    })
    for r in recordings:
        print(f"friction {r.friction:g}: {len(r)} frames, status {r.status} {r.message}")
    print(f"wrote {out} ({frames} frames, {out.stat().st_size / 1e6:.2f} MB) and {poster} "
          f"in {wall:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
