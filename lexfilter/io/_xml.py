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


def parse_xml(path, *, what, root_tag=None, text=None):
    """Parse an XML file (or `text`) safely; return the root element.

    Raises FileFormatError naming the file and the problem.
    """
    name = os.fspath(path) if path is not None else "<string>"
    if text is None:
        try:
            size = os.path.getsize(path)
        except OSError as exc:
            raise FileFormatError(f"{what} {name!r} cannot be read: {exc.strerror}") from None
        if size > MAX_XML_BYTES:
            raise FileFormatError(
                f"{what} {name!r} is {size} bytes, over the {MAX_XML_BYTES}-byte limit")
        with open(path, "rb") as fh:
            data = fh.read()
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
