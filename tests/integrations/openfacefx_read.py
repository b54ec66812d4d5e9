"""Reads Rhubarb result files with OpenFaceFX's own importers (openfacefx.importers, PyPI
openfacefx 0.24.0, MIT; installed by tools/install-openfacefx), for
crates/cli/tests/rhubarb_readers.rs:

    python openfacefx_read.py jobs.json result.json

jobs.json is a list of {"path": file, "fps": frame rate for .dat}. For each file, as OpenFaceFX's
`import` command does (importers.import_cues): its detect_format picks the parser from the
extension and the first line; its parser for that format (parse_rhubarb_tsv / _xml / _json,
parse_moho_dat) gives (start, end, shape) intervals in seconds; import_cues then builds its
viseme track from the file, reporting the shapes it had to remap. Everything is written to
result.json; any exception is written there too, and the exit code is 1.
"""

import json
import sys
import traceback

from openfacefx import importers


def read(job):
    path = job["path"]
    with open(path, encoding="utf-8") as f:
        text = f.read()
    fmt = importers.detect_format(path, text)
    if fmt == "tsv":
        intervals, duration = importers.parse_rhubarb_tsv(text)
    elif fmt == "xml":
        intervals, duration = importers.parse_rhubarb_xml(text)
    elif fmt == "json":
        intervals, duration = importers.parse_rhubarb_json(text)
    elif fmt == "dat":
        intervals, duration = importers.parse_moho_dat(text, job["fps"])
    else:
        raise ValueError(f"{path}: detected as {fmt}")
    _track, warnings = importers.import_cues(path, fps=job.get("fps"))
    return {
        "format": fmt,
        "intervals": [[s, e, shape] for s, e, shape in intervals],
        "duration": duration,
        "warnings": warnings,
    }


def main():
    jobs = json.load(open(sys.argv[1]))
    result = {}
    try:
        result["files"] = [read(job) for job in jobs]
    except Exception:
        result["exception"] = traceback.format_exc()
    with open(sys.argv[2], "w") as f:
        json.dump(result, f)
    sys.exit(1 if "exception" in result else 0)


main()
