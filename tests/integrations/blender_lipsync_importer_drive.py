"""Drives the "LipSync Importer & Blinker" add-on (io_import_lipSync_Importer.py, vendored in
blender_lipsync_importer/, GPL-2.0-or-later) in headless Blender, on Moho switch files (.dat)
that `xsheet rhubarb -f dat` wrote. Run by crates/cli/tests/rhubarb_blender_dat.rs:

    XSHEET_ADDON_DIR=tests/integrations/blender_lipsync_importer XSHEET_JOBS='[...]' \
        XSHEET_RESULT=out.json blender -b --factory-startup --python this-file

XSHEET_JOBS is a list of {"path": .dat file, "shapes": [shape key names]}. For each job, a mesh
with one shape key per name (and a Basis) is made active, the add-on's file path is set to the
job's file with its "Jlipsync Or Yolo" file type (one frame in, one frame out, no hold), and its
operator "Plot Keys to the Timeline" (lipsync.go) runs: its lipsyncer() reads the file (first
line skipped, then each line split by its regex into a frame number and a name) and calls its
createShapekey(name, frame) for each line whose name is a shape key's, which keys that shape key.

In Blender 2.80 and later createShapekey fails: it calls keyframe_insert with positional
arguments, which the API no longer takes. The script runs the operator as it is first and writes
that error to the result; then it runs the operator again with the module's createShapekey
replaced by a recorder of its (name, frame) calls, so that what the add-on's reader read is seen.
The frames and names recorded are written out.

The add-on's register() calls bpy.utils.register_module, which Blender 2.80 removed; when it
fails, this script does what it did: registers each of the add-on's classes and adds its
Scene.regMenuTypes pointer property (the failure is written to the result). Its reading and
keying code runs unchanged.
"""

import json
import os
import sys
import traceback

sys.path.insert(0, os.environ["XSHEET_ADDON_DIR"])

import bpy  # noqa: E402

result: dict = {"jobs": []}


def register(addon) -> None:
    try:
        addon.register()
        result["register"] = "its own"
    except AttributeError as e:
        result["register"] = f"its register() failed ({e}); registered its classes instead"
        for cls in (addon.menuTypes, addon.btn_lipsyncer, addon.btn_blinker,
                    addon.LipSyncBoneUI, addon.LipSyncUI):
            try:
                bpy.utils.register_class(cls)
            except Exception as e2:  # a panel for a region 3.x lacks is no part of the reading
                result.setdefault("not_registered", []).append(f"{cls.__name__}: {e2}")
        bpy.types.Scene.regMenuTypes = bpy.props.PointerProperty(type=addon.menuTypes)


def main() -> None:
    jobs = json.loads(os.environ["XSHEET_JOBS"])
    bpy.ops.wm.read_factory_settings(use_empty=True)
    import io_import_lipSync_Importer as addon

    register(addon)
    scene = bpy.context.scene
    for i, job in enumerate(jobs):
        mesh = bpy.data.meshes.new(f"mouth{i}")
        mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
        obj = bpy.data.objects.new(f"mouth{i}", mesh)
        scene.collection.objects.link(obj)
        bpy.context.view_layer.objects.active = obj
        obj.shape_key_add(name="Basis")
        for name in job["shapes"]:
            obj.shape_key_add(name=name)

        props = scene.regMenuTypes
        props.fpath = job["path"]
        props.enumFileTypes = "1"  # Jlipsync Or Yolo: in 1, out 1, hold 0
        props.enumModeTypes = "0"  # Lipsyncer
        props.offset = 0
        entry = {"path": job["path"]}
        try:
            entry["operator"] = sorted(bpy.ops.lipsync.go())
        except RuntimeError as e:
            lines = [ln for ln in str(e).splitlines() if "Error" in ln and "Traceback" not in ln]
            entry["keying_error"] = lines[-1].strip() if lines else str(e)
            calls = []
            keying = addon.createShapekey
            addon.createShapekey = lambda name, frame: calls.append([frame, name])
            try:
                entry["operator"] = sorted(bpy.ops.lipsync.go())
            finally:
                addon.createShapekey = keying
            entry["read"] = calls
        result["jobs"].append(entry)


try:
    main()
except Exception:
    result["exception"] = traceback.format_exc()
with open(os.environ["XSHEET_RESULT"], "w") as f:
    json.dump(result, f)
sys.exit(1 if "exception" in result else 0)
