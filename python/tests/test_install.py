"""`cmake --install` puts a working package at <prefix>/DEEP_PYTHON_INSTALL_DIR/libdeep (here the
install of the python/ folder of the build alone, into a scratch prefix)."""

import os
import pathlib
import subprocess
import sys

import pytest

import libdeep
from conftest import shared_file

BUILD = os.environ.get("DEEP_PYTHON_BUILD_DIR")


@pytest.mark.skipif(BUILD is None, reason="run by CTest (DEEP_PYTHON_BUILD_DIR unset)")
def test_installed_package_imports_and_reads(tmp_path):
    subprocess.run([os.environ["DEEP_CMAKE"], "--install", BUILD, "--prefix", tmp_path],
                   check=True, capture_output=True)
    site = tmp_path / os.environ["DEEP_PYTHON_INSTALL_DIR"]
    package = site / "libdeep"
    assert (package / "__init__.py").is_file() and (package / "__init__.pyi").is_file()
    assert (package / "py.typed").is_file()
    assert list(package.glob("_libdeep*.so"))
    probe = ("import libdeep, sys; im = libdeep.read(sys.argv[1]); "
             "print(libdeep.__file__, im.sample_count)")
    env = dict(os.environ, PYTHONPATH=str(site))
    out = subprocess.run([sys.executable, "-c", probe,
                          shared_file("openexr-images/LowResLeftView_Balls.exr")],
                         check=True, capture_output=True, text=True, env=env, cwd=tmp_path).stdout
    where, samples = out.split()
    assert pathlib.Path(where).resolve() == (package / "__init__.py").resolve()
    assert int(samples) == 162877


def test_version_and_module_layout():
    assert libdeep.__version__ == "0.1.0"
    assert issubclass(libdeep.Error, RuntimeError)
    assert pathlib.Path(libdeep.__file__).name == "__init__.py"
