"""Blender, headless, imports an exported gait:
``python tests/blender_import.py FILE FPS [RENDER.png EYE TARGET]`` sets the scene to FPS frames a
second (so that a frame is a clip frame) and prints one JSON line: the frames, the joints (BVH:
armature bones) or nodes (glTF: objects) and the root's path (m, Blender's Z-up world) at each
frame; with RENDER.png, also renders the first frame there (Cycles on the CPU, 320 x 240, a 60
degree vertical field of view as the env's camera has) from the camera at EYE looking at TARGET
(each "x,y,z" in Blender's world, m). Run in a subprocess by tests/test_export.py: bpy is heavy
and owns its process."""

import json
import sys

import bpy

path = sys.argv[1]
fps = int(sys.argv[2])
render = sys.argv[3] if len(sys.argv) > 3 else None
eye, target = ([float(v) for v in a.split(",")] for a in sys.argv[4:6]) if render else (None, None)
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps, scene.render.fps_base = fps, 1.0
if path.endswith(".bvh"):
    bpy.ops.import_anim.bvh(filepath=path, global_scale=1.0, use_fps_scale=False, update_scene_fps=False,
                            update_scene_duration=True, rotate_mode="NATIVE")
    armature = next(o for o in scene.objects if o.type == "ARMATURE")
    joints = len(armature.data.bones)
    root = armature.pose.bones["pelvis"]
    animated = armature

    def root_position():
        return list(armature.matrix_world @ root.head)
else:
    bpy.ops.import_scene.gltf(filepath=path)
    nodes = [o for o in scene.objects if o.type in ("MESH", "EMPTY")]
    joints = len(nodes)
    pelvis = scene.objects["pelvis"]
    animated = pelvis

    def root_position():
        return list(pelvis.matrix_world.translation)
keys = {round(k.co[0], 3) for fc in animated.animation_data.action.fcurves for k in fc.keyframe_points}
frames = len(keys)  # the frames Blender keyed: one per clip frame
scene.frame_start, scene.frame_end = int(min(keys)), int(max(keys))
path_xyz = []
for frame in range(scene.frame_start, scene.frame_start + frames):
    scene.frame_set(frame)
    path_xyz.append(root_position())
out = {"frames": frames, "joints": joints, "fps": scene.render.fps / scene.render.fps_base, "root": path_xyz}
if render:
    scene.frame_set(scene.frame_start)
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 16
    scene.render.resolution_x, scene.render.resolution_y = 320, 240
    scene.render.filepath = render
    import math

    import mathutils

    cam = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    cam.data.sensor_fit = "VERTICAL"
    cam.data.angle_y = math.radians(60.0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 3.0
    scene.collection.objects.link(sun)
    sun.rotation_euler = (0.6, 0.2, 0.8)
    world = bpy.data.worlds.new("world")
    world.color = (0.6, 0.65, 0.7)
    scene.world = world
    bpy.ops.mesh.primitive_plane_add(size=40, location=(target[0], target[1], 0.0))
    cam.location = mathutils.Vector(eye)
    cam.rotation_euler = (mathutils.Vector(target) - cam.location).to_track_quat("-Z", "Y").to_euler()
    bpy.ops.render.render(write_still=True)
print("BLENDER " + json.dumps(out))
