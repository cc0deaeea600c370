"""The benchmarks and experiments behind BENCHMARKS.md and docs/results: one package whose
scripts run as modules from the repository's root (``python -m bench.<folder>.<script>``);
:mod:`bench.common` holds what they share."""
