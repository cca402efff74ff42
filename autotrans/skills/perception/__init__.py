"""Perception: point-cloud files, cloud registration, cloud to laser scan, bin drop point."""
