"""The ``.. pydrake_system::`` directive of Drake's docstrings, for Sphinx.

Drake documents a LeafSystem's ports with a YAML block in its docstring::

    .. pydrake_system::

        name: ForwardKinematicsSystem
        input_ports:
        - limb_lengths_measured
        output_ports:
        - X_BP

Sphinx does not know the directive; this extension registers it and renders
the block as Drake's own documentation does: the input ports on the left,
the system's name in the middle, the output ports on the right (a docutils
table, so it works in every builder).
"""

import yaml
from docutils import nodes
from docutils.parsers.rst import Directive


def _ports(data, key, where):
    ports = data.get(key) or []
    if not isinstance(ports, list) or not all(isinstance(p, str) for p in ports):
        raise ValueError(f"{where}: {key} must be a list of port names")
    return ports


def _port(port, *, arrow_before):
    """A port's paragraph: its name as code, a note such as "(optional)" as text, and the arrow."""
    name, _, note = port.partition(" ")
    children = [nodes.literal(text=name)]
    if note:
        children.append(nodes.Text(f" {note}"))
    arrow = nodes.inline(text="→", classes=["pydrake-system-arrow"])
    return nodes.paragraph("", "", *([arrow, nodes.Text(" ")] + children if arrow_before else children + [nodes.Text(" "), arrow]))


def _entry(port=None, *, side):
    entry = nodes.entry()
    entry["classes"].append(f"pydrake-system-{side}")
    if port is not None:
        entry += _port(port, arrow_before=side == "output")
    return entry


class PydrakeSystem(Directive):
    """Render a system's name and ports as a three-column block."""

    has_content = True

    def run(self):
        where = f"{self.state.document.current_source}:{self.lineno}"
        try:
            data = yaml.safe_load("\n".join(self.content)) or {}
            if not isinstance(data, dict):
                raise ValueError(f"{where}: the block must be a YAML mapping")
            name = str(data.get("name", "system"))
            inputs = _ports(data, "input_ports", where)
            outputs = _ports(data, "output_ports", where)
        except (yaml.YAMLError, ValueError) as e:
            return [self.state.document.reporter.warning(f"pydrake_system: {e}", line=self.lineno)]

        rows = max(len(inputs), len(outputs), 1)
        table = nodes.table(classes=["pydrake-system"])
        group = nodes.tgroup(cols=3)
        table += group
        for width in (40, 20, 40):
            group += nodes.colspec(colwidth=width)
        head = nodes.thead()
        header = nodes.row()
        for text in ("input ports", "system", "output ports"):
            header += nodes.entry("", nodes.paragraph(text=text))
        head += header
        group += head
        body = nodes.tbody()
        for i in range(rows):
            row = nodes.row()
            row += _entry(inputs[i] if i < len(inputs) else None, side="input")
            if i == 0:
                cell = nodes.entry(morerows=rows - 1) if rows > 1 else nodes.entry()
                cell["classes"].append("pydrake-system-name")
                cell += nodes.paragraph("", "", nodes.strong(text=name))
                row += cell
            row += _entry(outputs[i] if i < len(outputs) else None, side="output")
            body += row
        group += body
        return [table]


def setup(app):
    app.add_directive("pydrake_system", PydrakeSystem)
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
