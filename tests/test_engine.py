"""The C++ engine's Python face: it is built, versioned, and maps its errors."""

import pytest

import lexfilter
from lexfilter import _engine, _errors


def test_engine_version_is_the_package_version():
    assert _engine.version() == lexfilter.__version__


@pytest.mark.parametrize("name", ["InvalidInputError", "NotABoundaryError", "NotACycleError",
                                  "SeedError", "BoundaryError", "DegenerateInputError",
                                  "LexfilterError"])
def test_engine_errors_become_lexfilter_errors_with_their_message(name):
    cls = getattr(_errors, name)
    with pytest.raises(cls, match="^engine says: 3 tetrahedra$") as info:
        _engine._raise_for_test(name, "engine says: 3 tetrahedra")
    assert type(info.value) is cls
    assert isinstance(info.value, ValueError)
