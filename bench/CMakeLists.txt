# Google Benchmark programs. Speed and memory targets are measured here, never in
# unit tests. Each module adds its benchmarks below.
