"""Safe parsing of the small XML files users exchange (.pp, .mlx, .mlp).

They come from other people: no entity declarations (billion laughs), no
external references, no internal DTD subset, a size cap; nothing in them is
ever executed. The refusals are defusedxml's; MeshLab's own files start with
a bare ``<!DOCTYPE FilterScript>`` (or ``PickedPoints``, ``MeshLabDocument``),
which stays allowed.
"""

import os
import xml.etree.ElementTree as ET

from defusedxml import DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden
from defusedxml.ElementTree import DefusedXMLParser

from .._errors import FileFormatError

MAX_XML_BYTES = 32 * 1024 * 1024


class _MeshLabXMLParser(DefusedXMLParser):
    """defusedxml's parser, letting through a DOCTYPE that only names the root element."""

    def __init__(self):
        super().__init__(target=ET.TreeBuilder(), forbid_dtd=True, forbid_entities=True,
                         forbid_external=True)

    def defused_start_doctype_decl(self, name, sysid, pubid, has_internal_subset):
        if has_internal_subset or sysid or pubid:
            super().defused_start_doctype_decl(name, sysid, pubid, has_internal_subset)


def _refusal(exc):
    """Why a defusedxml exception refused the file, in our words."""
    if isinstance(exc, EntitiesForbidden):
        return f"declares the entity {exc.name!r}"
    if isinstance(exc, ExternalReferenceForbidden):
        return f"references the external entity {exc.sysid!r}"
    return ("declares entities or external references (a DOCTYPE with an internal subset or "
            "an external DTD)")


def read_bounded(path, *, what, limit=MAX_XML_BYTES):
    """The bytes of a regular file of at most `limit` bytes.

    A device (``/dev/zero``), a FIFO or a folder is refused without reading
    (opening with ``O_NONBLOCK`` so a FIFO without writer does not block),
    and at most ``limit + 1`` bytes are ever read, whatever the size the
    file system reports.

    Raises FileFormatError naming the file and the problem.
    """
    import stat

    name = os.fspath(path)
    try:
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise FileFormatError(f"{what} {name!r} cannot be read: {exc.strerror}") from None
    try:
        st = os.fstat(fd)
        mode = st.st_mode
        if not stat.S_ISREG(mode):
            kind = ("a folder" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                    else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
                    else "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
            raise FileFormatError(f"{what} {name!r} is {kind}, not a regular file; refused")
        if st.st_size > limit:
            raise FileFormatError(
                f"{what} {name!r} is {st.st_size} bytes, over the {limit}-byte limit")
    except BaseException:
        os.close(fd)
        raise
    with open(fd, "rb", closefd=True) as fh:
        data = fh.read(limit + 1)
    if len(data) > limit:  # grew since fstat
        raise FileFormatError(f"{what} {name!r} is over the {limit}-byte limit")
    return data


def parse_xml(path, *, what, root_tag=None, text=None):
    """Parse an XML file (or `text`) safely; return the root element.

    Raises FileFormatError naming the file and the problem.
    """
    name = os.fspath(path) if path is not None else "<string>"
    if text is None:
        data = read_bounded(path, what=what)
    else:
        data = text.encode() if isinstance(text, str) else bytes(text)
        if len(data) > MAX_XML_BYTES:
            raise FileFormatError(f"{what} is over the {MAX_XML_BYTES}-byte limit")
    parser = _MeshLabXMLParser()
    try:
        parser.feed(data)
        root = parser.close()
    except (DTDForbidden, EntitiesForbidden, ExternalReferenceForbidden) as exc:
        raise FileFormatError(f"{what} {name!r} {_refusal(exc)}; refused for safety") from None
    except ET.ParseError as exc:
        raise FileFormatError(f"{what} {name!r} is not well-formed XML: {exc}") from None
    if root_tag is not None and root.tag != root_tag:
        raise FileFormatError(
            f"{what} {name!r} has root element <{root.tag}>, expected <{root_tag}>")
    return root
