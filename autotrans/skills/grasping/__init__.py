"""Grasp candidate detection, scoring, ranking, feasibility and quality metrics."""
