"""What a Meshcat recording keeps, read back from `Meshcat.StaticHtml()`: the HTML replays Meshcat's
own messages (msgpack, base64 in `data:` URLs), among them one `set_animation` with the recording.

msgpack is installed with distributed, a dependency of contactkit."""

import base64
import re

import msgpack
import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RotationMatrix

_MESSAGE = re.compile(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)")


def messages(html: str) -> list[dict]:
    """Every Meshcat message the page replays, in order."""
    return [msgpack.unpackb(base64.b64decode(blob), raw=False) for blob in _MESSAGE.findall(html)]


def recorded_tracks(html: str) -> dict:
    """{path: {track: {frame: value}}} of the page's recording ("/drake/..." paths; tracks
    ".position", ".quaternion", ".visible", ".scale"), and "fps" -> frames per second."""
    (animation,) = [m for m in messages(html) if m.get("type") == "set_animation"]
    tracks, fps = {}, None
    for entry in animation["animations"]:
        clip = entry["clip"]
        fps = clip["fps"]
        tracks[entry["path"]] = {t["name"]: {k["time"]: k["value"] for k in t["keys"]} for t in clip["tracks"]}
    tracks["fps"] = fps
    return tracks


def object_paths(html: str) -> set[str]:
    """The paths of every object the page creates (`set_object`)."""
    return {m["path"] for m in messages(html) if m.get("type") == "set_object"}


def pose_at(tracks: dict, path: str, frame: int) -> RigidTransform:
    """The recorded pose of `path` (relative to its parent) at `frame`."""
    x, y, z, w = tracks[path][".quaternion"][frame]
    return RigidTransform(RotationMatrix(Quaternion(w, x, y, z)), np.array(tracks[path][".position"][frame]))
