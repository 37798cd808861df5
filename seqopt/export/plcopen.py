"""PLCopen TC6 XML (v2.01): the block of :mod:`seqopt.export.st` as a project.

One ``pou`` of ``pouType="functionBlock"``: its interface holds the input, output,
constant and local variables (the start and stop tables with ``arrayValue`` initial
values, the timer ``fbClock`` as a ``derived`` type ``TON``) and its body the same
Structured Text statements. The file validates against the TC6 v2.01 schema
(``tc6_xml_v201.xsd``), so CODESYS, TwinCAT, Beremiz and other PLCopen importers take it.
The hand-over variables come with it: the valid flag ``bTablesValid`` (initially TRUE) and
the checksum ``dwTablesCrc`` (a DWORD, initially the CRC-32 of the exported tables) among
the locals, the table check in the body and its ``nError`` output, so the imported block
refuses to start from a cleared flag or tables that do not match the checksum as the ST
one does.

``creationDateTime`` is required by the schema; to keep the output reproducible it is
taken from ``SOURCE_DATE_EPOCH`` when set (the reproducible-builds convention) and is
otherwise the fixed placeholder 1970-01-01T00:00:00Z rather than the wall clock.
"""

from __future__ import annotations

import os
from datetime import datetime, timezone
from importlib.metadata import version

from lxml import etree

from seqopt.export.st import FB_NAME, FunctionBlock, Var, function_block
from seqopt.export.tables import SampledSchedule

NS = "http://www.plcopen.org/xml/tc6_0201"
XHTML = "http://www.w3.org/1999/xhtml"
_NSMAP = {None: NS, "xhtml": XHTML}
FUNCTION_BLOCK_TYPES = ("TON",)
"""Types of the block's variables that are function blocks (TC6 ``derived`` types)."""


def _el(parent, tag: str, **attrs) -> etree._Element:
    """A TC6-namespace child of ``parent`` with string attributes."""
    return etree.SubElement(parent, f"{{{NS}}}{tag}", {k: str(v) for k, v in attrs.items()})


def _xhtml(parent, tag: str, text: str, cdata: bool = False) -> etree._Element:
    """``<tag><xhtml:p>text</xhtml:p></tag>``: TC6's formatted text."""
    holder = _el(parent, tag)
    p = etree.SubElement(holder, f"{{{XHTML}}}p")
    p.text = etree.CDATA(text) if cdata else text
    return holder


def creation_time() -> str:
    """``SOURCE_DATE_EPOCH`` as an xsd:dateTime, else the fixed epoch (see module doc)."""
    try:
        stamp = int(os.environ.get("SOURCE_DATE_EPOCH", "0"))
    except ValueError:
        stamp = 0
    return datetime.fromtimestamp(stamp, tz=timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def _variable(parent, v: Var) -> None:
    """One ``<variable>``: type, initial value, documentation."""
    var = _el(parent, "variable", name=v.name)
    typ = _el(var, "type")
    if v.type == "ARRAY":
        arr = _el(typ, "array")
        _el(arr, "dimension", lower=0, upper=len(v.values) - 1)
        _el(_el(arr, "baseType"), "REAL")
        values = _el(_el(var, "initialValue"), "arrayValue")
        for x in v.values:
            _el(_el(values, "value"), "simpleValue", value=x)
    else:
        if v.type in FUNCTION_BLOCK_TYPES:
            _el(typ, "derived", name=v.type)
        else:
            _el(typ, v.type)
        if v.initial is not None:
            _el(_el(var, "initialValue"), "simpleValue", value=v.initial)
    if v.comment:
        _xhtml(var, "documentation", v.comment)


def _interface(pou, fb: FunctionBlock) -> None:
    iface = _el(pou, "interface")
    for tag, vars_, attrs in (("inputVars", fb.inputs, {}), ("outputVars", fb.outputs, {}),
                              ("localVars", fb.constants, {"constant": "true"}),
                              ("localVars", fb.locals, {})):
        section = _el(iface, tag, **attrs)
        for v in vars_:
            _variable(section, v)


def build_project(fb: FunctionBlock, project_name: str) -> etree._Element:
    """The ``<project>`` tree holding ``fb`` as its one POU."""
    root = etree.Element(f"{{{NS}}}project", nsmap=_NSMAP)
    _el(root, "fileHeader", companyName="", productName="seqopt",
        productVersion=version("seqopt"), creationDateTime=creation_time())
    content = _el(root, "contentHeader", name=project_name)
    _el(content, "Comment").text = "\n".join(fb.header)
    coords = _el(content, "coordinateInfo")
    for lang in ("fbd", "ld", "sfc"):
        _el(_el(coords, lang), "scaling", x=1, y=1)
    types = _el(root, "types")
    _el(types, "dataTypes")
    pou = _el(_el(types, "pous"), "pou", name=fb.name, pouType="functionBlock")
    _interface(pou, fb)
    body = _el(pou, "body")
    _xhtml(body, "ST", fb.body, cdata=True)
    _xhtml(pou, "documentation", "\n".join(fb.header))
    _el(_el(root, "instances"), "configurations")
    return root


def to_plcopen(sampled: SampledSchedule, name: str = FB_NAME) -> str:
    """The PLCopen TC6 v2.01 project text (UTF-8 XML) for ``sampled``."""
    fb = function_block(sampled, name)
    root = build_project(fb, project_name=fb.name)
    return etree.tostring(root, pretty_print=True, xml_declaration=True,
                          encoding="UTF-8").decode("utf-8")
