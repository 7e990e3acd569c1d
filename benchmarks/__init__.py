"""Benchmarks of prrr against the tools a user would otherwise pick, measured side by side.

Run ``python -m benchmarks`` (full mode: writes ``BENCHMARKS.md`` and ``benchmarks/results.json``) or
``python -m benchmarks --quick --out DIR`` (CI: tiny sizes, proves the harness runs; peers that are not
installed are skipped with a note). Every speed claim is a ratio of two timings taken in the same run,
interleaved repeat by repeat after a warm-up, reported as the median and the spread (min–max) over the
repeats. Peer libraries (DEAP, pymoo, SciPy) come from the ``bench`` extra: ``pip install -e '.[bench]'``.

Modules: :mod:`benchmarks.timing` (repeats, machine info, profiles), :mod:`benchmarks.scalar` (the
one-candidate-at-a-time reference statics), :mod:`benchmarks.peers` (DEAP, pymoo and SciPy runs of the
per-point rail problem), :mod:`benchmarks.suite` (the figures), :mod:`benchmarks.report` (Markdown).
``bench_path.py`` and ``bench_render.py`` are standalone scripts with a finer split of the path
optimiser's and the video's time.
"""
