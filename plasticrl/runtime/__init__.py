"""What the jobs lean on: atomic files without pickle (io), the run lock (lock), signals (faults), provenance,
the progress line (progress) and the kernel cache (kernel_cache)."""
