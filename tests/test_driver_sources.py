"""The driver's C is one translation unit in several files (driver.c and the
pieces it #includes): every piece is found, shipped, and part of the hash in
every simulator library's name, so that a changed piece never loads a stale
library."""
import re
import shutil
from types import SimpleNamespace

from walktune.codegen import names
from walktune.codegen.driver_io import DRIVER_IO_HEADER
from walktune.codegen.toolchain import (DRIVER_C, DRIVER_SHA, DRIVER_SOURCES, HELD_PIECES, PLAIN_DRIVER_SHA, driver_sha,
                                        driver_sources)
from walktune.model.params import BipedParams

#: the driver's files, in the order the compiler reads them (driver.c's header comment names each one's concept)
PIECES = ["driver.c", "driver_core.h", "driver_locate.h", "driver_loop.h", "driver_fixed.c", "driver_sampled.c", "driver_hold.c"]


def test_the_driver_is_its_pieces_each_a_small_module():
    assert [p.name for p in DRIVER_SOURCES] == PIECES
    # no hand-written driver file beside them that driver.c does not include (the hash would miss it)
    beside = {p.name for p in DRIVER_C.parent.iterdir() if p.name.startswith("driver") and p.suffix in (".c", ".h")}
    assert beside == set(PIECES)
    for path in DRIVER_SOURCES:
        assert len(path.read_text().splitlines()) < 500, path.name


def _copy(folder):
    for path in DRIVER_SOURCES:
        shutil.copy(path, folder / path.name)
    return folder / "driver.c"


def test_the_hash_covers_every_included_piece(tmp_path):
    """A copy hashes as the package's; a one-comment change in any one piece, or in the generated header,
    gives another hash each (and so another library name)."""
    driver = _copy(tmp_path)
    assert driver_sha(driver) == DRIVER_SHA
    seen = {DRIVER_SHA}
    for name in PIECES:
        piece = tmp_path / name
        text = piece.read_text()
        piece.write_text(text + "/* changed */\n")
        changed = driver_sha(driver)
        assert changed not in seen, name
        seen.add(changed)
        piece.write_text(text)
        assert driver_sha(driver) == DRIVER_SHA
    assert driver_sha(driver, DRIVER_IO_HEADER + "\n") not in seen


def test_a_piece_included_by_a_piece_is_hashed_too(tmp_path):
    """Includes are followed from the pieces as well (a new sub-piece is found without a list to update)."""
    driver = _copy(tmp_path)
    (tmp_path / "driver_extra.h").write_text("/* a sub-piece */\n")
    fixed = tmp_path / "driver_fixed.c"
    fixed.write_text(fixed.read_text() + '#include "driver_extra.h"\n')
    assert [p.name for p in driver_sources(driver)] == [*PIECES[:5], "driver_extra.h", *PIECES[5:]]
    before = driver_sha(driver)
    (tmp_path / "driver_extra.h").write_text("/* a changed sub-piece */\n")
    assert driver_sha(driver) != before


def test_a_changed_piece_renames_the_libraries(monkeypatch, tmp_path):
    """library_path keys on the pieces a library compiles: a changed driver.c renames every variant's
    library, a changed driver_sampled.c (compiled into the sampled controller's 'held' libraries only) the
    held ones and no other."""
    driver = _copy(tmp_path)
    biped = SimpleNamespace(params=BipedParams())  # the name reads the parameters only
    before = {v: names.library_path(biped, v) for v in ("joints", "held")}
    sampled = tmp_path / "driver_sampled.c"
    sampled.write_text(sampled.read_text().replace("#define FIFO_W 7", "#define FIFO_W 7 /* changed */"))
    monkeypatch.setattr(names, "DRIVER_SHA", driver_sha(driver))
    monkeypatch.setattr(names, "PLAIN_DRIVER_SHA", driver_sha(driver, held=False))
    after = {v: names.library_path(biped, v) for v in ("joints", "held")}
    assert after["joints"] == before["joints"]
    assert after["held"] != before["held"] and after["held"].parent == before["held"].parent
    main = tmp_path / "driver.c"
    main.write_text(main.read_text() + "/* changed */\n")
    monkeypatch.setattr(names, "DRIVER_SHA", driver_sha(driver))
    monkeypatch.setattr(names, "PLAIN_DRIVER_SHA", driver_sha(driver, held=False))
    again = {v: names.library_path(biped, v) for v in ("joints", "held")}
    assert again["joints"] != after["joints"] and again["held"] != after["held"]


def _code_lines(path):
    """The lines of a C file without its comments and blank lines."""
    text = re.sub(r"/\*.*?\*/", "", path.read_text(), flags=re.DOTALL)
    return [ln.strip() for ln in text.splitlines() if ln.strip() and not ln.strip().startswith("//")]


def test_a_held_piece_is_all_inside_its_macro():
    """The pieces left out of the other libraries' hash (HELD_PIECES) compile to nothing without WT_HELD:
    their code is one #ifdef WT_HELD ... #endif (so leaving them out of those names never loads a stale
    library), and the plain hash is the full one without them."""
    assert HELD_PIECES <= {p.name for p in DRIVER_SOURCES}
    for path in DRIVER_SOURCES:
        if path.name in HELD_PIECES:
            lines = _code_lines(path)
            assert lines[0] == "#ifdef WT_HELD" and lines[-1] == "#endif", path.name
            depth = 0
            for ln in lines:  # the first #ifdef closes at the last line only
                depth += ln.startswith("#if") - ln.startswith("#endif")
                assert depth > 0 or ln is lines[-1], (path.name, ln)
    assert PLAIN_DRIVER_SHA != DRIVER_SHA and driver_sha(held=False) == PLAIN_DRIVER_SHA
