"""A trailer's piece of the model: its body at the end of its link, and the copy of trailer
0's elements that puts every further trailer of a chain into the spec."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco

from ttwr_mj.core.errors import ModelError
from ttwr_mj.core.topology import Trailer
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.mjcf.elements import SpecElements
from ttwr_mj.plants.mujoco.mjcf.tractor import BODY_HEIGHT, box_inertia

#: The prefix of the elements the copy of trailer 0 for trailer k brings, until renamed.
COPY_PREFIX = "copy{k}:"
#: The fields of the elements that refer to another element by name.
_REFERENCES = {"pairs": ("geomname1", "geomname2"), "excludes": ("bodyname1", "bodyname2"),
               "equalities": ("name1", "name2"), "sensors": ("objname", "refname")}
_DROPPED = ("keys", "textures", "materials", "meshes")
_NAMED = ("bodies", "joints", "geoms", "sites", "equalities", "sensors", "pairs")


def add_trailer(spec: mujoco.MjSpec, path: str | Path, k: int) -> None:
    """Add trailer ``k >= 1`` to ``spec``: a copy of trailer 0's elements in the MJCF file
    ``path`` (its link with the hitch hinges, its body and wheels, and what refers to them:
    its gear equality, its wheels' floor pairs and excludes, its pose sensors), hitched at
    the axle midpoint Q_{k-1} of trailer k - 1 as trailer 0 is at P, and renamed for
    trailer k (:func:`ttwr_mj.plants.mujoco.names.trailer_renames`); the copy's keyframe is
    dropped, and so are the assets it brings (the scene's textures and materials). Its
    parameters are written afterwards, as trailer 0's are (:func:`set_trailer`,
    :func:`~ttwr_mj.plants.mujoco.mjcf.hitch.set_hitch`).

    Raises
    ------
    ModelError
        If the copy brings an element that has no name for trailer k.
    """
    template = mujoco.MjSpec.from_file(str(path))
    prefix = COPY_PREFIX.format(k=k)
    el = SpecElements(spec, path)
    frame = el.body(names.trailer_names(k - 1).body).add_frame()  # at Q_{k-1}
    before = {kind: len(getattr(spec, kind)) for kind in _DROPPED}
    frame.attach_body(SpecElements(template, path).body(names.trailer_names(0).link), prefix,
                      "")
    renames = {prefix + old: new for old, new in names.trailer_renames(k).items()}
    for kind, count in before.items():  # what the copy appended (a skybox has no name)
        for element in list(getattr(spec, kind))[count:]:
            spec.delete(element)
    for kind in _NAMED:
        for element in getattr(spec, kind):
            if element.name.startswith(prefix):
                if element.name not in renames:
                    raise ModelError(f"{element.name.removeprefix(prefix)!r} in {path} "
                                     f"has no name for trailer {k} (names.trailer_renames)")
                element.name = renames[element.name]
    for kind, fields in _REFERENCES.items():
        for element in getattr(spec, kind):
            for field in fields:
                value = getattr(element, field)
                if value == prefix:  # no reference, prefixed by the copy
                    setattr(element, field, "")
                elif value.startswith(prefix):
                    setattr(element, field, renames[value])


def set_trailer(el: SpecElements, k: int, trailer: Trailer) -> None:
    """Write trailer ``k``: frame and COM at Q_k = (-a_k, 0, 0) in its link's frame; yaw
    inertia I_rd about Q_k; its chassis box of that yaw inertia."""
    elements = names.trailer_names(k)
    body = el.body(elements.body)
    body.pos = (-trailer.link_length, 0.0, 0.0)
    body.mass = trailer.mass
    body.ipos = (0.0, 0.0, 0.0)
    body.inertia = box_inertia(trailer.mass, trailer.yaw_inertia)
    side = math.sqrt(6.0 * trailer.yaw_inertia / trailer.mass) / 2.0
    el.geom(elements.chassis).size = (side, side, BODY_HEIGHT / 2.0)
