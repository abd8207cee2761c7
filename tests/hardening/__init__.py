"""Issue 9: signing wired into every part, crashes and restarts."""
