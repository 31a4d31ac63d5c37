"""Every damaged or hostile file (the OpenEXR project's Damaged/ set) through libdeep.read raises
libdeep.Error with a one-line message naming the file: never a crash, a hang or another
exception. list_parts and read_sample_counts either answer or raise libdeep.Error too."""

import pytest

import libdeep
from conftest import SHARED

DAMAGED = sorted(p for p in (SHARED / "damaged").glob("*") if p.is_file() and p.suffix != ".rst")


@pytest.mark.skipif(not DAMAGED, reason="no shared test data")
def test_the_damaged_set_is_there():
    assert len(DAMAGED) > 150


@pytest.mark.parametrize("path", DAMAGED, ids=[p.name[:60] for p in DAMAGED])
def test_read_raises_error_naming_the_file(path):
    with pytest.raises(libdeep.Error) as caught:
        libdeep.read(path, threads=1)
    message = str(caught.value)
    assert path.name in message
    assert "\n" not in message and "\r" not in message
    for probe in (libdeep.list_parts, libdeep.read_sample_counts):
        try:
            probe(path)
        except libdeep.Error as e:
            assert path.name in str(e)
