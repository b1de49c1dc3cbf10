"""The driver's io struct: the generated C header and the Python
`ctypes.Structure` agree field by field (names, offsets, sizes), as the C
compiler lays the struct out; a library compiled for another layout is refused."""
import ctypes
import dataclasses
import subprocess

import pytest

from walktune.codegen.driver_io import DRIVER_IO, SIZES, DriverIO, header
from walktune.codegen.toolchain import DRIVER_C, DRIVER_IO_H, check_compiler
from walktune.plant.layout import AUX, P
from walktune.sim import adaptive
from walktune.sim.kernels import Kernels

#: stand-ins for one variant's CasADi kernels (named `t`), so that driver.c links alone
_STUBS = """
typedef long long int wt_int;
#define STUB(k) int wt_##k##_t(const double **a, double **r, wt_int *i, double *w, int m) { return 1; } \\
    int wt_##k##_t_work(wt_int *a, wt_int *r, wt_int *i, wt_int *w) { *a = *r = 8; *i = *w = 1; return 0; }
STUB(dp) STUB(fq) STUB(eval)
"""


def _library(tmp_path, fields):
    """driver.c compiled against the header of `fields` (and stub kernels)."""
    (tmp_path / DRIVER_IO_H).write_text(header(fields))
    (tmp_path / "stubs.c").write_text(_STUBS)
    so = tmp_path / "driver_t.so"
    subprocess.run(check_compiler().split() + ["-O0", "-fPIC", "-shared", "-Wall", "-Werror", "-DWT_V=t",
                                               f"-I{tmp_path}", str(DRIVER_C), str(tmp_path / "stubs.c"),
                                               "-o", str(so), "-lm"], check=True, capture_output=True, text=True)
    return so


def _compiled_fields(lib, variant):
    """[(name, offset, size)] of the wt_io struct as the library was compiled, and sizeof(wt_io)."""
    fn = getattr(lib, f"wt_io_field_{variant}")
    fn.restype = ctypes.c_char_p
    off, size = ctypes.c_longlong(), ctypes.c_longlong()
    out, i = [], 0
    while (name := fn(i, ctypes.byref(off), ctypes.byref(size))) is not None:
        out.append((name.decode(), off.value, size.value))
        i += 1
    fn(-1, ctypes.byref(off), ctypes.byref(size))
    return out, size.value


@pytest.fixture(scope="module")
def matching(tmp_path_factory):
    """driver.c compiled against the declared header (once for the tests here)."""
    return _library(tmp_path_factory.mktemp("driver_io"), DRIVER_IO)


def _python_fields():
    return [(f.name, getattr(DriverIO, f.name).offset, getattr(DriverIO, f.name).size) for f in DRIVER_IO]


def test_the_header_and_the_python_struct_agree_field_by_field(matching):
    lib = ctypes.CDLL(str(matching))
    fields, size = _compiled_fields(lib, "t")
    assert [f[0] for f in fields] == [f.name for f in DRIVER_IO]
    assert fields == _python_fields()
    assert size == ctypes.sizeof(DriverIO)
    assert adaptive.layout_problem(lib, "t") is None
    # ints and doubles mixed: the padding is the compiler's, and ctypes follows it
    assert {f.ctype for f in DRIVER_IO} == {"int", "double"}
    assert size > 4 * sum(f.ctype == "int" for f in DRIVER_IO) + 8 * sum(f.ctype == "double" for f in DRIVER_IO) - 8


def test_the_loaded_kernels_driver_has_the_declared_layout(biped):
    ks = Kernels.for_biped(biped)
    drv = ks.driver("ideal")
    fields, size = _compiled_fields(drv.lib, "ideal")
    assert fields == _python_fields() and size == ctypes.sizeof(DriverIO)
    sizes = (ctypes.c_longlong * len(SIZES))()
    drv.lib.wt_sizes_ideal(sizes)
    assert dict(zip(SIZES, sizes)) == SIZES == {"NX": 18, "NQ": 3, "NZ": 21, "NSTAGE": 7, "NG": 27,
                                                "NAUX": AUX.size, "NP": P.size}


@pytest.mark.parametrize("change", ["type", "order", "extra"])
def test_a_library_of_another_layout_is_refused(tmp_path, change):
    fields = list(DRIVER_IO)
    i = next(k for k, f in enumerate(fields) if f.name == "nmax")
    if change == "type":
        fields[i] = dataclasses.replace(fields[i], ctype="double")
    elif change == "order":
        fields[i], fields[i + 1] = fields[i + 1], fields[i]
    else:
        fields.append(dataclasses.replace(fields[i], name="spare"))
    so = _library(tmp_path, tuple(fields))
    with pytest.raises(RuntimeError, match="compiled for another layout: .*(wt_io|sizeof)"):
        adaptive.Driver(so, "t")


def test_a_matching_library_gives_a_workspace_and_typed_calls(matching):
    import numpy as np

    drv = adaptive.Driver(matching, "t")
    ws = drv.workspace()
    ws.io.nmax, ws.io.fresh = 4, 1
    z, p = np.zeros(SIZES["NZ"]), np.zeros(SIZES["NP"])
    thr, armed = np.ones(SIZES["NG"]), np.ones(SIZES["NG"])
    T, Z, AUXS = np.zeros(8), np.zeros((8, SIZES["NZ"])), np.zeros((8, SIZES["NAUX"]))
    assert ws.run(z, p, thr, armed, T, Z, AUXS, 2) == adaptive.Code.KERNEL_FAILED  # the stub kernel fails
    with pytest.raises(ValueError, match="from row 6 cannot hold 4 float64 rows"):
        ws.run(z, p, thr, armed, T, Z, AUXS, 6)
    with pytest.raises(ValueError, match="driver samples"):
        ws.run(z, p, thr, armed, T, Z[:, :5].copy(), AUXS, 0)
    # a wrong size, dtype or memory layout is refused, never read past
    with pytest.raises(ValueError, match=r"driver argument z: expected a float64 vector of shape \(21,\), got "
                                         r"float64 \(5,\)"):
        ws.run(z[:5].copy(), p, thr, armed, T, Z, AUXS, 0)
    with pytest.raises(ValueError, match="driver argument z: .* got float32"):
        ws.run(z.astype(np.float32), p, thr, armed, T, Z, AUXS, 0)
    with pytest.raises(ValueError, match="driver samples"):
        ws.run(z, p, thr, armed, T.astype(np.float32), Z, AUXS, 0)
    with pytest.raises((ValueError, TypeError), match="contiguous"):
        ws.run(z, p, thr, armed, T, np.zeros((8, 2 * SIZES["NZ"]))[:, ::2], AUXS, 0)
    frozen = p.copy()
    frozen.flags.writeable = False
    with pytest.raises((ValueError, TypeError), match="writable"):
        ws.run(z, frozen, thr, armed, T, Z, AUXS, 0)
    # fixed RK4 steps need the step and probe kernels, which this library (as a mode-specialized one) lacks
    ws.io.dt = 1e-3
    assert ws.run(z, p, thr, armed, T, Z, AUXS, 0) == adaptive.Code.NO_FIXED_STEPS
