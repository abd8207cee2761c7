"""mavlink_sim."""
