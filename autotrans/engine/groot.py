"""Export the registry as a Groot2 palette: a BT.CPP v4 file holding only a TreeNodesModel."""

from __future__ import annotations

from xml.sax.saxutils import escape, quoteattr

from autotrans.engine.registry import Registry


def treenodes_model(registry: Registry, include_builtins: bool = False) -> str:
    """The TreeNodesModel of every node (BT.CPP's built-ins only when asked: Groot2 knows them already)."""
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', '<root BTCPP_format="4">', "  <TreeNodesModel>"]
    for spec in registry:
        if spec.builtin and not include_builtins:
            continue
        lines.append(f"    <{spec.kind.value} ID={quoteattr(spec.node_id)}>")
        for port in spec.ports:
            attrs = f"name={quoteattr(port.name)} type={quoteattr(port.type_name)}"
            if port.default is not None:
                attrs += f" default={quoteattr(str(port.default))}"
            lines.append(
                f"      <{port.direction.value}_port {attrs}>{escape(port.description)}</{port.direction.value}_port>"
            )
        lines.append(f"    </{spec.kind.value}>")
    lines += ["  </TreeNodesModel>", "</root>", ""]
    return "\n".join(lines)
