"""Writing the frames of :mod:`ttwr_mj.output.video`: an H.264 MP4 through mediapy
(:func:`write_video`) and a PNG through Pillow (:func:`write_image`), each written whole or
not at all."""

from __future__ import annotations

import io
import os
import shutil
from collections.abc import Iterable
from pathlib import Path

import imageio_ffmpeg
import mediapy
import numpy as np
from PIL import Image

from ttwr_mj.jobs.files import atomic_write_bytes

__all__ = ["CRF", "X264_PRESET", "use_ffmpeg", "write_image", "write_video"]

CRF = 30  # H.264 constant rate factor: small files, the scene is mostly flat colour
X264_PRESET = "veryfast"  # a third of the encoding time of the default (medium)


def use_ffmpeg() -> None:
    """Point mediapy at the system ffmpeg, or at the one imageio-ffmpeg ships."""
    mediapy.set_ffmpeg(shutil.which("ffmpeg") or imageio_ffmpeg.get_ffmpeg_exe())


def write_video(path: str | Path, frames: Iterable[np.ndarray], fps: float) -> np.ndarray:
    """Encode ``frames`` (all the same size) to an H.264 MP4 at ``fps``; returns the last
    frame. The file is written whole or not at all (a temporary name, then renamed).

    Raises
    ------
    OSError
        ffmpeg could not write the file (a full disk): ``filename`` is ``path``, the message
        ffmpeg's last line; no temporary file is left.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    use_ffmpeg()
    frames = iter(frames)
    last = next(frames)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        with mediapy.VideoWriter(tmp, shape=last.shape[:2], fps=fps, crf=CRF,
                                 ffmpeg_args=["-preset", X264_PRESET]) as writer:
            writer.add_image(last)
            for last in frames:  # the last one is returned
                writer.add_image(last)
        os.replace(tmp, path)
    except (RuntimeError, BrokenPipeError) as exc:  # mediapy's report of a failed ffmpeg
        lines = [line for line in str(exc).splitlines() if line.strip()]
        raise OSError(None, f"ffmpeg could not write the video: "
                            f"{lines[-1] if lines else type(exc).__name__}", str(path)) from exc
    finally:
        tmp.unlink(missing_ok=True)
    return last


def write_image(path: str | Path, pixels: np.ndarray) -> None:
    """Write an RGB image (H, W, 3) as PNG, atomically
    (:func:`~ttwr_mj.jobs.files.atomic_write_bytes`)."""
    buf = io.BytesIO()
    Image.fromarray(pixels).save(buf, format="png")
    atomic_write_bytes(path, buf.getvalue())
