"""The behaviour-tree engine: node registry, XML loader, built-in nodes, runner, rendering."""
