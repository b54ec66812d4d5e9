"""Types of xsheet's extension module (re-exported by the package `xsheet`)."""

from os import PathLike
from typing import Iterator, List, Optional, Sequence, Tuple, Union

_Path = Union[str, "PathLike[str]"]

__version__: str

class Error(Exception):
    """Every error xsheet raises; its message is the one `xsheet` prints after `xsheet: error: `."""

class IoError(Error):
    """A file could not be read or written (the message names it)."""

class ParseError(Error):
    """The input is not in the format it claims to be, or is damaged (file and line named)."""

class UnknownPhoneError(ParseError):
    """A phone label that the alphabet does not have (`lenient=True` maps it instead)."""

class InvalidCutsError(Error):
    """Cuts that are well-formed one by one but not together: overlapping, unsorted, negative."""

class ConfigError(Error):
    """A setting that cannot be used: an fps of zero, an unknown rule, format or recognizer."""

class ModelError(Error):
    """A model that is not installed or cannot be loaded; the message says how to install it."""

class RecognizerError(Error):
    """A recogniser failed on the audio it was given (or found no speech in it)."""

class DeviceError(Error):
    """An audio device that cannot be found, opened or kept running (the message names it)."""

class EngineError(Error):
    """An engine xsheet runs failed: a resampler, an encoder, a speech engine, a program."""

class StateError(Error):
    """A call out of turn: samples pushed after the input was finished, say."""

class InternalError(Error):
    """A bug in xsheet (a Rust panic caught at the boundary): the interpreter goes on."""

class Warning(UserWarning):
    """What xsheet says about an input it could still use: the command's `xsheet: warning:` lines."""

class Cuts:
    """Phoneme cuts: the timed phones (and words) of a recording."""

    @staticmethod
    def read(
        path: _Path,
        format: Optional[str] = None,
        *,
        alphabet: Optional[str] = None,
        lenient: bool = False,
    ) -> "Cuts":
        """Reads a cut file (TextGrid, TIMIT, HTK, Festival, MBROLA, Sphinx, JSON, TSV)."""
    @staticmethod
    def parse(
        text: str,
        format: Optional[str] = None,
        *,
        alphabet: Optional[str] = None,
        lenient: bool = False,
    ) -> "Cuts":
        """Reads cuts from text, the format given or told from the content."""
    @property
    def phones(self) -> List[Tuple[str, float, float]]:
        """`(phone, start, end)`: lower-case ARPAbet, seconds."""
    @property
    def words(self) -> List[Tuple[str, float, float]]:
        """`(word, start, end)`."""
    @property
    def alphabet(self) -> str:
        """The alphabet the labels were written in."""
    def export(self, format: str = "tsv") -> str:
        """The cuts as a cut file (`xsheet cuts --format FORMAT`); see `cut_formats()`."""
    def __len__(self) -> int: ...

class Frame:
    """One video frame: the strip it shows, its phone, and the eyes and emotion layers."""

    index: int
    """Frame number from 0."""
    time: float
    """Start in seconds (index / fps)."""
    from_key: int
    """The keyframe blended from (1 to 8)."""
    to_key: int
    """The keyframe blended toward (equal to `from_key` for a hold)."""
    offset: int
    """Position in the strip, 0 to 4 (0 is `from_key` itself)."""
    nearest_key: int
    """The keyframe nearest to what the frame shows."""
    phone: str
    """The phone, lower-case ARPAbet (`pau` for a pause)."""
    phone_index: int
    """The phone's index in the animation's phone sequence."""
    eyes: str
    """`open`, `half` or `blink`."""
    emotion: Optional[str]
    """The emotion overlay (`love`, `question`...), or None."""
    def to_dict(self) -> dict: ...

class Animation:
    """Frames of a mouth animation, with the phones they came from."""

    @property
    def fps(self) -> float: ...
    @property
    def duration(self) -> float:
        """Length in seconds (the end of the last cut)."""
    @property
    def frames(self) -> List[Frame]: ...
    @property
    def phones(self) -> List[Tuple[str, float, float, int, int, str]]:
        """`(phone, start, end, first_frame, frames, keys)` for every phone the rules saw."""
    def export(
        self,
        format: str = "json",
        *,
        preston_blair: bool = False,
        sound_file: Optional[str] = None,
    ) -> str:
        """The frames in an output format (`json`, `xsheet`, `tsv`, `rhubarb-tsv`,
        `rhubarb-json`, `rhubarb-xml`, `dat`): the text `xsheet sync --format` writes."""
    def __len__(self) -> int: ...

class Result:
    """What `sync` gives: cuts, animation, frames, warnings, exports."""

    @property
    def cuts(self) -> Cuts: ...
    @property
    def animation(self) -> Animation: ...
    @property
    def frames(self) -> List[Frame]: ...
    @property
    def warnings(self) -> List[str]: ...
    def export(
        self,
        format: str = "json",
        *,
        preston_blair: bool = False,
        sound_file: Optional[str] = None,
    ) -> str:
        """Byte for byte what `xsheet sync AUDIO --format FORMAT` writes (same settings)."""

class Syncer:
    """The ears loaded once, and the rules: one per worker or thread."""

    def __init__(
        self,
        recognizer: str = "auto",
        *,
        fps: float = 30.0,
        rounding: str = "cumulative",
        rules: str = "all",
        model: Optional[str] = None,
        threads: int = 1,
        window: str = "pack",
        strict: bool = False,
        no_check: bool = False,
        external: Optional[str] = None,
        external_format: Optional[str] = None,
    ) -> None: ...
    def sync(self, audio: _Path, transcript: Optional[str] = None) -> Result: ...
    def cuts(self, audio: _Path, transcript: Optional[str] = None) -> Cuts: ...
    def sync_files(self, audio: Sequence[_Path]) -> List[Union[Result, Error]]:
        """Many recordings in one run: a Result, or the Error raised, for each, in order."""
    @property
    def source_name(self) -> str: ...
    @property
    def notices(self) -> List[str]: ...

def sync(
    audio: _Path,
    transcript: Optional[str] = None,
    *,
    recognizer: str = "auto",
    fps: float = 30.0,
    rounding: str = "cumulative",
    rules: str = "all",
    model: Optional[str] = None,
    threads: int = 1,
    window: str = "pack",
    strict: bool = False,
    no_check: bool = False,
    external: Optional[str] = None,
    external_format: Optional[str] = None,
) -> Result:
    """Lip-syncs a recording (`xsheet sync`): cuts, frames and exports."""

def cuts(
    audio: _Path,
    transcript: Optional[str] = None,
    *,
    recognizer: str = "auto",
    model: Optional[str] = None,
    threads: int = 1,
    window: str = "pack",
    strict: bool = False,
    no_check: bool = False,
    external: Optional[str] = None,
    external_format: Optional[str] = None,
) -> Cuts:
    """The phoneme cuts of a recording (`xsheet cuts`)."""

def animate(
    cuts: Cuts,
    *,
    fps: float = 30.0,
    rounding: str = "cumulative",
    rules: str = "all",
    transcript: Optional[str] = None,
) -> Animation:
    """Runs the rules over cuts (`xsheet animate`)."""

def export(
    animation: Animation,
    format: str = "json",
    *,
    preston_blair: bool = False,
    sound_file: Optional[str] = None,
) -> str:
    """`animation.export(format)`."""

def formats() -> List[Tuple[str, str]]:
    """The output formats: `(name, description)`."""

def cut_formats() -> List[str]:
    """The cut formats `Cuts.export` writes."""

def duration(audio: _Path) -> float:
    """A WAV file's length in seconds, from its header."""

class LiveFrame:
    """One frame as a live session sent it."""

    frame: Frame
    """The frame (its picture, phone, eyes, emotion)."""
    index: int
    """Frame number from 0."""
    time: float
    """Its start in seconds."""
    provenance: str
    """`final` (as offline), `provisional` (before its lookahead came) or `fallback`."""
    latency_ms: Optional[float]
    """Capture-to-emit latency in ms, or None when that sound is no longer known."""

class Live:
    """A live session: iterate over it for its frames as they go out."""

    def __iter__(self) -> Iterator[LiveFrame]: ...
    def __next__(self) -> LiveFrame: ...
    def push(self, samples: Sequence[float], rate: int = 16000) -> None:
        """Mono samples in [-1, 1] for a session started with `pushed=True`."""
    def finish_input(self) -> None:
        """No more samples: the last frames go out and the iterator ends."""
    def stop(self) -> dict:
        """Stops the session; its statistics (frames, overruns, latency p50/p95/max, ahead_of_audio, unread)."""
    @property
    def output_delay(self) -> float:
        """D, in seconds."""
    @property
    def fps(self) -> float: ...
    @property
    def recognizer(self) -> str: ...
    def __enter__(self) -> "Live": ...
    def __exit__(self, *exc: object) -> bool: ...

def live(
    audio: Optional[_Path] = None,
    *,
    delay_ms: float = 150.0,
    device: Optional[str] = None,
    pushed: bool = False,
    push_rate: int = 16000,
    fps: float = 30.0,
    rounding: str = "cumulative",
    rules: str = "all",
    fallback: str = "hold",
    recognizer: str = "auto",
    limit_seconds: Optional[float] = None,
) -> Live:
    """Starts a live session (a WAV at real-time pace, a device, or pushed samples)."""
