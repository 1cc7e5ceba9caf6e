"""Meshcat drawings shared by the stations and the alignment diagram: wrench arrows, operator points."""
