"""Bad input raises an xsheet.Error with the command's message; nothing crashes the interpreter."""

import subprocess
import sys

import pytest

import xsheet
from conftest import FIXTURES, cli_error


def raised(call) -> xsheet.Error:
    with pytest.raises(xsheet.Error) as info:
        call()
    return info.value


def test_a_missing_recording_raises_the_commands_message(root, monkeypatch):
    monkeypatch.chdir(root)
    e = raised(lambda: xsheet.sync("fixtures/nowhere.wav", recognizer="words"))
    assert isinstance(e, xsheet.IoError)
    assert str(e) == cli_error("sync", "fixtures/nowhere.wav", "--recognizer", "words")


@pytest.mark.parametrize(
    "content",
    [b"", b"RIFF", b"not a wav file at all" * 10, b"RIFF\x24\x00\x00\x00WAVEfmt \x10\x00\x00\x00\x01\x00"],
    ids=["empty", "four-bytes", "text", "cut-header"],
)
def test_a_damaged_recording_raises_not_crashes(tmp_path, content):
    bad = tmp_path / "bad.wav"
    bad.write_bytes(content)
    e = raised(lambda: xsheet.sync(str(bad), "hello", recognizer="words"))
    assert str(e) == cli_error("sync", bad, "--transcript", "hello", "--recognizer", "words")
    e = raised(lambda: xsheet.cuts(str(bad), recognizer="words"))
    assert str(e) == cli_error("cuts", bad, "--recognizer", "words")


def test_a_folder_is_no_recording(tmp_path):
    e = raised(lambda: xsheet.sync(str(tmp_path), recognizer="words"))
    assert str(e) == cli_error("sync", tmp_path, "--recognizer", "words")


@pytest.mark.parametrize(
    "kwargs,args",
    [
        ({"fps": 0}, ["--fps", "0"]),
        ({"rules": "all,-nosuchrule"}, ["--rules", "all,-nosuchrule"]),
        ({"rounding": "sideways"}, ["--rounding", "sideways"]),
        ({"recognizer": "ears"}, ["--recognizer", "ears"]),
    ],
)
def test_bad_settings_raise_config_errors_with_the_commands_messages(kwargs, args):
    e = raised(lambda: xsheet.sync(str(FIXTURES / "love.wav"), **kwargs))
    assert isinstance(e, xsheet.ConfigError)
    assert str(e) == cli_error("sync", FIXTURES / "love.wav", *args)


def test_an_unknown_format_is_a_config_error():
    cuts = xsheet.Cuts.read(FIXTURES / "love.tsv")
    e = raised(lambda: xsheet.animate(cuts).export("gif"))
    assert isinstance(e, xsheet.ConfigError)
    assert str(e) == cli_error("animate", "--cuts", FIXTURES / "love.tsv", "--format", "gif")
    e = raised(lambda: cuts.export("docx"))
    assert str(e) == cli_error("cuts", "--convert", FIXTURES / "love.tsv", "--format", "docx")


def test_a_bad_cut_file_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.tsv"
    bad.write_text("start\tend\tphone\n0.0\t0.1\tm\n0.1\tzero\taa\n")
    e = raised(lambda: xsheet.Cuts.read(bad))
    assert isinstance(e, xsheet.ParseError)
    assert str(e) == cli_error("animate", "--cuts", bad)
    assert "bad.tsv" in str(e) and "3" in str(e)
    unknown = tmp_path / "unknown.tsv"
    unknown.write_text("start\tend\tphone\n0.0\t0.1\tqq\n")
    e = raised(lambda: xsheet.Cuts.read(unknown, alphabet="arpabet"))
    assert isinstance(e, xsheet.UnknownPhoneError)
    assert str(e) == cli_error("animate", "--cuts", unknown, "--alphabet", "arpabet")


def test_a_panic_becomes_an_exception_and_the_interpreter_goes_on():
    code = (
        "import xsheet, xsheet._xsheet as x\n"
        "try:\n    x._panic_for_test()\nexcept xsheet.InternalError as e:\n    print('caught', e)\n"
        "print(len(xsheet.animate(xsheet.Cuts.parse('start\\tend\\tphone\\n0\\t0.2\\tm\\n'), fps=10)))\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("caught internal error") and "index out of bounds" in lines[0]
    assert lines[1] == "2"  # 0.2 s at 10 fps: the module still works after the panic


def test_the_error_family():
    names = ["IoError", "ParseError", "InvalidCutsError", "ConfigError", "ModelError", "RecognizerError"]
    for name in names + ["DeviceError", "EngineError", "StateError", "InternalError"]:
        assert issubclass(getattr(xsheet, name), xsheet.Error)
    assert issubclass(xsheet.UnknownPhoneError, xsheet.ParseError)
    assert xsheet.Error.__module__ == "xsheet"


def test_a_missing_file_names_its_cause_once():
    with pytest.raises(xsheet.IoError) as e:
        xsheet.duration("/no/such/take.wav")
    assert str(e.value).count("No such file") == 1, str(e.value)
