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
