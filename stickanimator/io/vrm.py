"""VRM (0.x and 1.0) humanoid bone maps, and VRM 0.x's -z facing turned to glTF's +z.

VRM 1.0: `extensions.VRMC_vrm.humanoid.humanBones = {boneName: {"node": i}}`.
VRM 0.x: `extensions.VRM.humanoid.humanBones = [{"bone": boneName, "node": i}, ...]`.
"""

from __future__ import annotations

from ..core.skeleton import Avatar, turned_about_y


def human_bones(gltf) -> tuple[dict[str, int], int | None]:
    """(VRM bone name -> node index, VRM major version) or ({}, None) for plain glTF."""
    ext = gltf.extensions or {}
    if "VRMC_vrm" in ext:
        bones = (ext["VRMC_vrm"].get("humanoid") or {}).get("humanBones") or {}
        return {
            str(k): int(v["node"]) for k, v in bones.items() if isinstance(v, dict) and "node" in v
        }, 1
    if "VRM" in ext:
        bones = (ext["VRM"].get("humanoid") or {}).get("humanBones") or []
        out = {}
        for entry in bones:
            if isinstance(entry, dict) and "bone" in entry and entry.get("node", -1) >= 0:
                out[str(entry["bone"])] = int(entry["node"])
        return out, 0
    return {}, None


def turned_to_face_plus_z(avatar: Avatar) -> Avatar:
    """The avatar turned 180 degrees about +y: VRM 0.x models face -z, ours face +z.

    Roots' local transforms, bind-space vertices and inverse binds are all turned, so
    skinning in the rest pose gives the turned mesh."""
    return turned_about_y(avatar, 180.0)
