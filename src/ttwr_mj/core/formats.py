"""The versions of the formats the testbed writes and reads, and what changed in each
(``docs/migrations.md``).

- ``scenario``: scenario files (their top-level ``schema``, :mod:`ttwr_mj.sim.config`);
- ``results``: the JSON files and CSV sidecars a command writes (their ``provenance`` record
  says ``formats``, :func:`ttwr_mj.sim.provenance.provenance`);
- ``trajectory``: ``trajectory.json`` beside ``trajectory.csv``
  (:meth:`ttwr_mj.core.trajectory.Trajectory.save`);
- ``statuses``: the set of run statuses (:class:`ttwr_mj.core.trajectory.Status`).

A file without a version is version 1 (everything written before versions were written). A
loader reads its format's current version and the one before, and refuses any other with
:func:`check_format`'s error, which names the change.
"""

from __future__ import annotations

from ttwr_mj.core.errors import ConfigError

__all__ = ["CHANGES", "FORMATS", "check_format"]

#: The current version of each format.
FORMATS: dict[str, int] = {"scenario": 2, "results": 2, "trajectory": 2, "statuses": 3}

#: (format, version) -> what that version changed from the one before.
CHANGES: dict[tuple[str, int], str] = {
    ("scenario", 2): "the floor's friction moved from [mujoco] friction to [ground] friction",
    ("results", 2): "the provenance record names the formats; bench.json keeps retired "
                    "figures in its history (closed_loop_fused_ratio)",
    ("trajectory", 2): "the plant's record (meta.plant) holds the ground (friction, patches) "
                       "in place of patches, and its settings no longer hold the friction",
    ("statuses", 2): "'tipped' (tipped over, reared up or flew: a physical regime) is no "
                     "longer 'diverged'",
    ("statuses", 3): "'jackknifed' (a hitch reached |beta_k| = pi/2, the end of its steering "
                     "range, on any engine; the message names the hitch) replaces 'singular' "
                     "(the same limit, on the slip-free plants only), which reads as it",
}


def check_format(kind: str, found: object, where: str) -> int:
    """Return the version ``found`` (None: 1) of format ``kind`` if this code reads it (the
    current one or the one before), else raise ConfigError naming ``where`` (the file), the
    version and the change.
    """
    current = FORMATS[kind]
    version = 1 if found is None else found
    if isinstance(version, bool) or not isinstance(version, int) \
            or version not in (current - 1, current):
        newer = isinstance(version, int) and not isinstance(version, bool) and version > current
        why = ("written by a newer ttwr-mj: upgrade it" if newer else
               f"version {current} changed: {CHANGES[(kind, current)]}")
        raise ConfigError(f"{where}: {kind} format {version!r} is not one this ttwr-mj reads "
                          f"({current - 1} or {current}; docs/migrations.md): {why}")
    return version
