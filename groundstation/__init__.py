"""dolphin-gcs: the ground station and the experiment."""
