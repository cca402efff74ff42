"""The named task trees (BehaviorTree.CPP v4 XML), installed as package data."""
