"""Safe parsing of the small XML files users exchange (.pp, .mlx, .mlp).

They come from other people: no entity declarations (billion laughs), no
external references, a size cap; nothing in them is ever executed.
"""

import os
import re
import xml.etree.ElementTree as ET

from .._errors import FileFormatError

MAX_XML_BYTES = 32 * 1024 * 1024
_FORBIDDEN = re.compile(rb"<!ENTITY|<!DOCTYPE[^>]*\[|SYSTEM\s+[\"']|PUBLIC\s+[\"']", re.I)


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
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise FileFormatError(f"{what} {name!r} is not well-formed XML: {exc}") from None
    if root_tag is not None and root.tag != root_tag:
        raise FileFormatError(
            f"{what} {name!r} has root element <{root.tag}>, expected <{root_tag}>")
    return root
