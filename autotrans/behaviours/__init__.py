"""Behaviour-tree leaves: thin adapters between blackboard ports and skills."""
