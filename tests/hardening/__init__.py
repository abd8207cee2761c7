"""Hardening: signing wired into every part, lossy links, crashes and restarts, fuzzing, fleets."""
