"""`cmake --install` puts the package into the interpreter's site-packages: installed into a
temporary root (DESTDIR), it imports from there alone, converts and reads, and converts DICOM
with the DICOM (GDCM) module it carries."""

import os
import subprocess
import sys
import textwrap

import pydicom.data
import pytest

BUILD = os.environ.get("VOXWALL_BUILD_DIR")
SITE = os.environ.get("VOXWALL_PYTHON_INSTALL_DIR")
CMAKE = os.environ.get("VOXWALL_CMAKE", "cmake")

CHECK = textwrap.dedent("""
    import os, sys
    import numpy as np
    import voxwall
    pkg = sys.argv[1]
    assert os.path.dirname(os.path.abspath(voxwall.__file__)) == pkg, voxwall.__file__
    assert os.path.dirname(voxwall._voxwall.__file__) == pkg, voxwall._voxwall.__file__
    a = (np.arange(5 * 6 * 7) % 251).astype(np.uint8).reshape(5, 6, 7)
    assert (voxwall.convert(a, "a.store").read() == a).all()
    s = voxwall.convert(sys.argv[2], "mr.store")
    assert s.dims == (64, 64, 1) and s.dtype == np.uint16, s
    assert "VOXWALL_GDCM_MODULE" not in os.environ
    with open("/proc/self/maps") as f:
        loaded = {l.split()[-1] for l in f if l.rstrip().endswith("libvoxwall_gdcm.so")}
    print(sorted(loaded))
    assert loaded == {os.path.join(pkg, "libvoxwall_gdcm.so")}, loaded
""")


@pytest.mark.skipif(not BUILD or not SITE, reason="run by ctest (VOXWALL_BUILD_DIR, "
                    "VOXWALL_PYTHON_INSTALL_DIR from CMake)")
def test_cmake_install_into_a_root_imports_and_converts_from_there(tmp):
    root = tmp / "root"
    r = subprocess.run([CMAKE, "--install", BUILD], env=dict(os.environ, DESTDIR=str(root)),
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    pkg = root / SITE.lstrip("/") / "voxwall"
    files = sorted(os.listdir(pkg))
    assert files[0] == "__init__.py" and files[2] == "libvoxwall_gdcm.so", files
    assert files[1].startswith("_voxwall.") and files[1].endswith(".so"), files
    dicom = tmp / "dicom"
    dicom.mkdir()
    mr = pydicom.data.get_testdata_file("MR_small.dcm")
    (dicom / "mr.dcm").write_bytes(open(mr, "rb").read())
    work = tmp / "work"
    work.mkdir()
    # Only the installed package on the path (as the system site-packages would put it), run
    # from elsewhere, with none of the build's variables.
    env = {k: v for k, v in os.environ.items() if not k.startswith("VOXWALL_")}
    env["PYTHONPATH"] = str(pkg.parent)
    r = subprocess.run([sys.executable, "-c", CHECK, str(pkg), str(dicom)], cwd=work, env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
