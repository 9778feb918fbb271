# Run inside Blender: import a GLB/glTF or BVH and print, as one JSON line, the animation's
# frame range and the world positions of some bones at some frames.
#   blender --background --factory-startup --python blender_probe.py -- KIND FILE FPS FIRST \
#       FRAMES NAMES
# KIND glb|bvh; FPS the scene's frame rate (glTF keys are placed at time x fps); FIRST the
# Blender frame of our frame 0 (glTF import starts at 0, BVH at frame_start); FRAMES and NAMES
# comma-separated. Positions are in Blender's Z-up world, as Blender shows them.
import json
import sys

import numpy

numpy.bool = bool  # Debian's Blender 3.4 glTF importer still uses numpy.bool

import bpy  # noqa: E402

kind, path, fps, first, frames, names = sys.argv[sys.argv.index("--") + 1 :]
fps, first = int(fps), int(first)
frames = [int(f) for f in frames.split(",")]
names = names.split(",")
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = fps
if kind == "glb":
    bpy.ops.import_scene.gltf(filepath=path)
else:
    import builtins

    import io_anim_bvh.import_bvh as bvh_importer

    # Debian's Blender 3.4 runs Python 3.11, where its BVH importer's open(path, "rU") fails
    def _open(file, mode="r", *args, **kwargs):
        return builtins.open(file, mode.replace("U", ""), *args, **kwargs)

    bvh_importer.open = _open
    bpy.ops.import_anim.bvh(
        filepath=path, frame_start=first, update_scene_fps=True, update_scene_duration=True
    )
armature = next(o for o in bpy.data.objects if o.type == "ARMATURE")
action = armature.animation_data.action
start, end = action.frame_range
out = {"frame_start": start, "frame_end": end, "fps": scene.render.fps, "positions": {}}
for f in frames:
    scene.frame_set(first + f)
    out["positions"][str(f)] = {
        n: list(armature.matrix_world @ armature.pose.bones[n].head) for n in names
    }
print("PROBE " + json.dumps(out))
