"""Sphinx directives of seqopt's documentation.

``seqopt-schema``: the field reference of an input file, generated at build time from its
pydantic schema by :func:`seqopt.schema.reference.markdown`::

    ```{seqopt-schema} seqopt.schema.problem.SolverOptions
    :label-prefix: options
    :table: solver
    ```

``:json: true`` writes JSON paths instead of TOML tables, ``:table:`` names the table the
class stands for when it is not a file's top level, ``:heading-level:`` sets the
headings' level (default 2).

The generated Markdown is parsed in place, headings included, so the page shows exactly
what the schema says.
"""

from __future__ import annotations

import importlib

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles


def _flag(argument: str | None) -> bool:
    return directives.choice((argument or "true").strip().lower(), ("true", "false")) == "true"


class SchemaReference(SphinxDirective):
    """The reference of every field under one pydantic class (the argument, a dotted
    path)."""

    required_arguments = 1
    option_spec = {"json": _flag, "label-prefix": directives.unchanged_required,
                   "heading-level": directives.positive_int,
                   "table": directives.unchanged_required}

    def run(self) -> list[nodes.Node]:
        from seqopt.schema.reference import markdown

        module_name, _, class_name = self.arguments[0].rpartition(".")
        schema = getattr(importlib.import_module(module_name), class_name)
        text = markdown(schema, json=self.options.get("json", False),
                        heading_level=self.options.get("heading-level", 2),
                        label_prefix=self.options.get("label-prefix", "schema"),
                        root_table=self.options.get("table", ""))
        for module in ("seqopt.schema.reference", module_name):
            self.env.note_dependency(importlib.import_module(module).__file__)
        container = nodes.section()
        container.document = self.state.document
        nested_parse_with_titles(self.state, StringList(text.splitlines(), self.arguments[0]),
                                 container)
        return container.children


def setup(app):
    app.add_directive("seqopt-schema", SchemaReference)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
