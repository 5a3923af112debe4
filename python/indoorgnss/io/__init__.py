"""File formats: IF sample recordings and their ION metadata, observation files, trajectories."""
