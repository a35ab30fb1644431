#!/usr/bin/env python3
"""Writes the seed inputs of both fuzz targets into fuzz/seeds/<target>/ (not committed: the
committed fuzz/corpus/ is the minimised corpus grown from these; see README.md).

deck_parser: the shared decks (tests/data/decks/) and small variants of them.
element_solver: the cases of tests/data/single_line.json, encoded as checks.rs's
ElementCase::decode reads them (every number a tag byte 0 and a little-endian f64), plus a few
variants (a guess, custom options, weightless, buoyant, special values).
"""
import json
import pathlib
import shutil
import struct

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "fuzz" / "seeds"
DECKS = ROOT / "tests" / "data" / "decks"


def number(v):
    return b"\x00" + struct.pack("<d", v)


def special(k):
    """Tag 4k + 1: checks.rs's SPECIAL[k] (0 NaN, 1 inf, 2 -inf, 3 0, 6 5e-324, 8 MAX, ...)."""
    return bytes([4 * k + 1])


def element(l, h, L, EA, W, CB, on_seabed, guess=None, options=None):
    flags = int(on_seabed) | (2 if guess else 0) | (4 if options else 0)
    out = b"".join(number(v) for v in (l, h, L, EA, W, CB)) + bytes([flags])
    if guess:
        out += number(guess[0]) + number(guess[1])
    if options:
        out += number(options[0]) + bytes([options[1]])
    return out


def write(target, name, data):
    d = OUT / target
    d.mkdir(parents=True, exist_ok=True)
    (d / name).write_bytes(data)


def deck_seeds():
    for path in sorted(DECKS.iterdir()):
        if path.suffix not in (".map", ".dat"):
            continue
        text = path.read_text(encoding="utf-8")
        stem = path.stem
        write("deck_parser", f"{stem}", text.encode())
        write("deck_parser", f"{stem}-crlf", text.replace("\n", "\r\n").encode())
        write("deck_parser", f"{stem}-bom-tabs", ("\ufeff" + text.replace(" ", "\t")).encode())
        # The SOLVER OPTIONS header dropped: its rows then fall into LINE PROPERTIES (an error).
        lines = text.splitlines()
        write("deck_parser", f"{stem}-no-options",
              "\n".join(l for l in lines if "SOLVER" not in l.upper()).encode())
    oc3 = (DECKS / "OC3Hywind_MAP.dat").read_text(encoding="utf-8")
    write("deck_parser", "oc3-no-repeat", oc3.replace("repeat 240 120", " repeat 240 120").encode())
    write("deck_parser", "oc3-many-repeats", oc3.replace("repeat 240 120", "repeat 1 2 3 4 5 6 7 8 9 10 360 -720 1e300").encode())
    write("deck_parser", "oc3-bare-length", oc3.replace("902.2", "#").encode())
    write("deck_parser", "oc3-huge-x", oc3.replace("853.87", "1.7e308").encode())
    write("deck_parser", "regression-repeat-overflow",
          oc3.replace("853.87   0 ", "1.7e308   1.7e308 ").replace("repeat 240 120", "repeat 45").encode())
    write("deck_parser", "oc3-flags", oc3.replace("tension_fair tension_anch", "omit_contact seg_size 10 diagnostic bogus").encode())
    write("deck_parser", "oc3-options", oc3.replace("repeat 240 120", "outer_tol 1e-6\nouter_max_its 5e2\ninner_ftol 0\ninner_max_its 100\nhelp\n-snes_rtol 1e-12\nbogus 1").encode())
    fig4 = (DECKS / "fig4.map").read_text(encoding="utf-8")
    write("deck_parser", "fig4-repeat", (fig4 + "repeat 120 240\n").encode())
    write("deck_parser", "fig4-depth", fig4.replace("-350", "depth").encode())
    write("deck_parser", "fig4-zero-diam", fig4.replace("0.25", "0").encode())
    write("deck_parser", "fig4-huge-E", fig4.replace("200E9", "1e308").encode())
    write("deck_parser", "fig4-guesses", fig4.replace("#90", "#").replace("#-80", "#").encode())
    write("deck_parser", "empty", b"")
    write("deck_parser", "headers-only",
          b"--- LINE DICTIONARY ---\n--- NODE PROPERTIES ---\n--- LINE PROPERTIES ---\n")


def element_seeds():
    cases = json.loads((ROOT / "tests" / "data" / "single_line.json").read_text())["cases"]
    for c in cases:
        args = (c["l"], c["h"], c["L"], c["EA"], c["W"], c["CB"], c["anchor_on_seabed"])
        write("element_solver", c["id"], element(*args))
    s01 = (325.0, 350.0, 500.0, 9817477042.468103, 2877.2448123750364, 0.0)
    write("element_solver", "S01-guess", element(*s01, False, guess=(6e5, 1.5e6)))
    write("element_solver", "S01-bad-guess", element(*s01, False, guess=(-1.0, float("nan"))))
    write("element_solver", "S01-tight", element(*s01, False, options=(1e-15, 255)))
    write("element_solver", "S01-loose", element(*s01, False, options=(0.5, 1)))
    write("element_solver", "S01-no-iterations", element(*s01, False, options=(1e-9, 0)))
    write("element_solver", "weightless-taut", element(110.0, 20.0, 100.0, 1e9, 0.0, 0.0, True))
    write("element_solver", "weightless-slack", element(50.0, 20.0, 100.0, 1e9, 0.0, 0.0, False))
    write("element_solver", "buoyant", element(80.0, -60.0, 120.0, 3.8e8, -500.0, 0.0, False))
    write("element_solver", "flat-on-seabed", element(902.0, 0.0, 900.0, 1e9, 800.0, 0.1, True))
    write("element_solver", "vertical-folded", element(0.0, -100.0, 300.0, 1e9, 800.0, 0.0, False))
    # Special values (tags 4k + 1) in place of l and EA.
    base = element(*s01, True)
    write("element_solver", "nan-l", special(0) + base[9:])
    write("element_solver", "subnormal-l", special(6) + base[9:])
    write("element_solver", "max-EA", base[:27] + special(8) + base[36:])


if __name__ == "__main__":
    shutil.rmtree(OUT, ignore_errors=True)
    deck_seeds()
    element_seeds()
    for target in ("deck_parser", "element_solver"):
        print(target, len(list((OUT / target).iterdir())), "seeds")
