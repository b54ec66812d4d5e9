"""Picks the shipped default among evaluated models: the one with the higher keyframe-class frame
accuracy on timit-dev (what the mouth shows); models within 0.5 points of the best (about 120 of
timit-dev's 23,876 frames: a tie) are decided by fewer parameters (less CPU in the audio thread).
It is written again as models/acoustic/default.*
(json "name" and "weights_file" changed, weights byte-identical, SHA-256 unchanged); the others
stay under their own names.  Usage: promote.py EVAL.json MODELS_DIR"""

import json
import shutil
import sys
from pathlib import Path

ev = json.loads(Path(sys.argv[1]).read_text())
d = Path(sys.argv[2])
top = max(r["keyframe_class_accuracy"] for r in ev)
best = min((r for r in ev if r["keyframe_class_accuracy"] >= top - 0.005), key=lambda r: r["n_params"])
doc = json.loads((d / f"{best['model']}.json").read_text())
shutil.copyfile(d / doc["weights_file"], d / "default.bin")
doc["trained"]["exported_as"] = (f"default (the {best['model']} run: best keyframe-class accuracy on timit-dev, "
                                 "ties within 0.5 points going to the smaller model)")
doc["trained"]["run_name"] = best["model"]
doc["name"] = "default"
doc["weights_file"] = "default.bin"
(d / "default.json").write_text(json.dumps(doc, indent=1) + "\n")
for f in (d / f"{best['model']}.json", d / f"{best['model']}.bin", d / f"{best['model']}.card.md"):
    f.unlink(missing_ok=True)
print(f"promote: {best['model']} -> default (keyframe class {best['keyframe_class_accuracy']}, phone {best['phone_accuracy']})")
run_name = best["model"]
for r in ev:
    if r["model"] == run_name:
        r["model"] = "default"
        r["run_name"] = run_name
Path(sys.argv[1]).write_text(json.dumps(ev, indent=1) + "\n")
