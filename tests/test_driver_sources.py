"""The driver's C is one translation unit in several files (driver.c and the
pieces it #includes): every piece is found, shipped, and part of the hash in
every simulator library's name, so that a changed piece never loads a stale
library."""
import shutil
from types import SimpleNamespace

from walktune.codegen import names
from walktune.codegen.driver_io import DRIVER_IO_HEADER
from walktune.codegen.toolchain import DRIVER_C, DRIVER_SHA, DRIVER_SOURCES, driver_sha, driver_sources
from walktune.model.params import BipedParams

#: the driver's files, in the order the compiler reads them (driver.c's header comment names each one's concept)
PIECES = ["driver.c", "driver_locate.h", "driver_fixed.c", "driver_sampled.c"]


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
    assert [p.name for p in driver_sources(driver)] == [*PIECES[:3], "driver_extra.h", PIECES[3]]
    before = driver_sha(driver)
    (tmp_path / "driver_extra.h").write_text("/* a changed sub-piece */\n")
    assert driver_sha(driver) != before


def test_a_changed_piece_renames_the_libraries(monkeypatch, tmp_path):
    """library_path keys on DRIVER_SHA: with a piece changed, every variant's library has a new name."""
    driver = _copy(tmp_path)
    biped = SimpleNamespace(params=BipedParams())  # the name reads the parameters only
    before = names.library_path(biped, "joints")
    sampled = tmp_path / "driver_sampled.c"
    sampled.write_text(sampled.read_text().replace("#define FIFO_W 7", "#define FIFO_W 7 /* changed */"))
    monkeypatch.setattr(names, "DRIVER_SHA", driver_sha(driver))
    after = names.library_path(biped, "joints")
    assert after != before and after.parent == before.parent
