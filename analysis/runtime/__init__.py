"""How the analysis runs, independent of what it computes.

* :mod:`analysis.runtime.parallel` -- the one place that starts processes: a map over any
  :class:`concurrent.futures.Executor` (or worker processes), in order, with progress and one
  clear error for a dead pool; and time-limited workers for measurements
  (``run_with_time_limits``);
* :mod:`analysis.runtime.cache` -- the on-disk result cache (JSON with a checksum);
* :mod:`analysis.runtime.fingerprint` -- the fingerprint of the source a cached result depends
  on, part of every cache key.
"""
