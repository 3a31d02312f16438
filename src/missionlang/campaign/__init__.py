"""Campaigns: many seeded trials of one mission, the paper's Table I measured over them.

The package owns ``missionlang campaign`` below the CLI: :mod:`.metrics` (the ONE place that
says what a pick, a pick time, an end-to-end success and a tracking error are, as pure
functions over a run's transitions and sampled signals), :mod:`.stats` (Wilson score and
Newcombe difference intervals, aggregation over trials), :mod:`.trials` (one trial on the sim,
the local process pool, the optional dask.distributed cluster, the progress bar) and
:mod:`.report` (Markdown, JSON and PNG plots; matplotlib only there, only when writing).

Nothing heavy is imported here or at the top of :mod:`.metrics` and :mod:`.stats`: the
compiler, adapters and runner load inside :func:`.trials.run_trial`, dask inside
:func:`.trials.run_dask`, matplotlib inside :func:`.report.write_plots`. Imports missionlang's
runner, compiler, adapters and units; must not import the CLI.
"""

from __future__ import annotations

__all__ = ["metrics", "report", "stats", "trials"]
