"""What every layer uses and that knows nothing of buildings: atomic file writes, on-disk caches,
the C kernels' loading, parameter parsing."""
