# Benchmarks (Google Benchmark) arrive with the stages they measure.
