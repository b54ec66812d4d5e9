"""xsheet: keyframe lip-sync for natural voice (Pechter 2004).

A recording (and its transcript) in; phoneme cuts, the frames of an 8-keyframe mouth
animation, and exports (JSON, X-sheet, TSV, Rhubarb's formats, Moho .dat) out:

    >>> import xsheet
    >>> result = xsheet.sync("love.wav", "I love <love> you.")
    >>> result.frames[0].from_key
    1
    >>> open("love.json", "w").write(result.export("json"))

Every call runs the same library the `xsheet` command runs, so the same input gives the same
bytes. Errors are `xsheet.Error` and its subclasses, with the command's messages; warnings are
`xsheet.Warning` (through Python's `warnings`). The GIL is released while audio is heard, so
threads run side by side.

A live session is an iterator of frames, each with its latency:

    >>> for frame in xsheet.live("love.wav", delay_ms=150):
    ...     print(frame.index, frame.frame.from_key, frame.provenance, frame.latency_ms)

`xsheet.distributed` lip-syncs a folder across a Dask cluster.
"""

from ._xsheet import (
    Animation,
    ConfigError,
    Cuts,
    DeviceError,
    EngineError,
    Error,
    Frame,
    InternalError,
    InvalidCutsError,
    IoError,
    Live,
    LiveFrame,
    ModelError,
    ParseError,
    RecognizerError,
    Result,
    StateError,
    Syncer,
    UnknownPhoneError,
    Warning,
    __version__,
    animate,
    cut_formats,
    cuts,
    duration,
    export,
    formats,
    live,
    sync,
)

__all__ = [
    "Animation",
    "ConfigError",
    "Cuts",
    "DeviceError",
    "EngineError",
    "Error",
    "Frame",
    "InternalError",
    "InvalidCutsError",
    "IoError",
    "Live",
    "LiveFrame",
    "ModelError",
    "ParseError",
    "RecognizerError",
    "Result",
    "StateError",
    "Syncer",
    "UnknownPhoneError",
    "Warning",
    "__version__",
    "animate",
    "cut_formats",
    "cuts",
    "duration",
    "export",
    "formats",
    "live",
    "sync",
]
