"""Safe parsing of the small XML files users exchange (.pp, .mlx, .mlp).

They come from other people: no entity declarations (billion laughs), no
external references, a size cap; nothing in them is ever executed.
"""

import os
import re
import xml.etree.ElementTree as ET
import xml.parsers.expat

from .._errors import FileFormatError

MAX_XML_BYTES = 32 * 1024 * 1024
# fast byte-level refusal for the common (ASCII/UTF-8) spelling; the expat
# pass below is the real guard. Only DTD syntax is matched, so text such as
# name="SYSTEM 'A'" in an attribute is not a false alarm.
_FORBIDDEN = re.compile(rb"<!ENTITY|<!DOCTYPE[^>]*(\[|\sSYSTEM\s|\sPUBLIC\s)", re.I)


class _Refused(Exception):
    pass


def _parse_refusing_entities(data):
    """ElementTree parse after an expat pass whose handlers refuse any DTD content.

    The byte-level check in :func:`parse_xml` misses other encodings (a
    UTF-16 file spells ``<!ENTITY`` with NUL bytes in between), so a first
    expat pass, which decodes whatever the file declares, refuses an internal
    DTD subset, entity and notation declarations and external entity
    references (the technique of defusedxml); only then does ElementTree
    build the tree.
    """
    expat = xml.parsers.expat.ParserCreate()

    def doctype(name, sysid, pubid, has_internal_subset):
        if has_internal_subset or sysid or pubid:
            raise _Refused("has a DOCTYPE with an internal subset or an external reference")

    def entity(name, *args):
        raise _Refused(f"declares the entity {name!r}")

    def notation(name, *args):
        raise _Refused(f"declares the notation {name!r}")

    def external(context, base, sysid, pubid):
        raise _Refused(f"references the external entity {sysid!r}")

    expat.StartDoctypeDeclHandler = doctype
    expat.EntityDeclHandler = entity
    expat.UnparsedEntityDeclHandler = entity
    expat.NotationDeclHandler = notation
    expat.ExternalEntityRefHandler = external
    try:
        expat.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        raise ET.ParseError(str(exc)) from None
    return ET.fromstring(data)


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
    if _FORBIDDEN.search(data):
        raise FileFormatError(
            f"{what} {name!r} declares entities or external references; refused for safety")
    try:
        root = _parse_refusing_entities(data)
    except _Refused as exc:
        raise FileFormatError(f"{what} {name!r} {exc}; refused for safety") from None
    except ET.ParseError as exc:
        raise FileFormatError(f"{what} {name!r} is not well-formed XML: {exc}") from None
    if root_tag is not None and root.tag != root_tag:
        raise FileFormatError(
            f"{what} {name!r} has root element <{root.tag}>, expected <{root_tag}>")
    return root
