"""The class list and the phone->keyframe table, read from the Rust sources where they are data
(crates/core/src/phone.rs PHONES, crates/core/src/keymap.rs DEFAULT_TABLE), so there is one table."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def classes():
    """The 41 lower-case ARPAbet names in xsheet_core::Phone order."""
    text = (ROOT / "crates/core/src/phone.rs").read_text()
    body = text[text.index("const PHONES"):]
    body = body[: body.index("];")]
    names = re.findall(r'\(\s*\w+\s*,\s*"([a-z]+)"\s*,\s*\w+\s*\)', body)
    if len(names) != 41:
        raise RuntimeError(f"phone.rs: found {len(names)} phones in PHONES, expected 41")
    return names


def keymap():
    """phone name -> (kind, keys) from DEFAULT_TABLE: ('one', (k,)), ('two', (a, b)) or
    ('allo', (at_start, elsewhere))."""
    text = (ROOT / "crates/core/src/keymap.rs").read_text()
    body = text[text.index("const DEFAULT_TABLE"):]
    body = body[: body.index("];")]
    rows = re.findall(r"\(\s*(\w+)\s*,\s*(one|two|allo)\(([\d,\s]+)\)\s*\)", body)
    names = classes()
    if len(rows) != 41:
        raise RuntimeError(f"keymap.rs: found {len(rows)} rows in DEFAULT_TABLE, expected 41")
    out = {}
    for (variant, kind, keys), name in zip(rows, names):
        if variant.lower() != name:
            raise RuntimeError(f"keymap.rs: row {variant} is not in phone order (expected {name})")
        out[name] = (kind, tuple(int(k) for k in keys.split(",")))
    return out


def frame_key_of_class():
    """Per class index, the keyframe (1..8) a frame of that phone shows when word position is
    unknown: a single key; a diphthong's first key; an allophone's `elsewhere` form
    (KeySpec::first(at_start = false))."""
    km = keymap()
    res = []
    for name in classes():
        kind, keys = km[name]
        res.append(keys[1] if kind == "allo" else keys[0])
    return res


if __name__ == "__main__":
    for n, k in zip(classes(), frame_key_of_class()):
        print(n, k, keymap()[n])
