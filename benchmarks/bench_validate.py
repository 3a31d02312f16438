"""Validation speed: ``missionlang validate`` against ``check-jsonschema`` as whole processes,
side by side in one run, and the compile time of a generated 500-state mission.

    python benchmarks/bench_validate.py [--runs 9] [--json FILE]

Keys written with --json: ours_s, check_jsonschema_s, ratio (ours / peer, median wall time of
one process), compile_500_states_ms (median), plus p90 figures and the conditions.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from benchmarks.generate import chain_mission  # noqa: E402


def _exe(name: str) -> str:
    found = shutil.which(name, path=str(Path(sys.executable).parent)) or shutil.which(name)
    if not found:
        raise SystemExit(f"{name} is not installed (pip install '.[test]')")
    return found


def _time_process(cmd: list[str]) -> float:
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{proc.stdout}{proc.stderr}")
    return elapsed


def _p90(values: list[float]) -> float:
    return statistics.quantiles(values, n=10)[-1] if len(values) > 1 else values[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=9)
    parser.add_argument("--mission", default=str(REPO / "missions" / "preflight.yaml"))
    parser.add_argument("--json", dest="json_file")
    args = parser.parse_args()
    runs = max(5, args.runs)
    env_note = {"OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS")}

    ours_cmd = [_exe("missionlang"), "validate", "--quiet", args.mission]
    peer_cmd = [_exe("check-jsonschema"), "--schemafile",
                str(REPO / "schemas" / "mission.schema.json"), args.mission]
    _time_process(ours_cmd)  # warm the file cache for both
    _time_process(peer_cmd)
    ours, peer = [], []
    for _ in range(runs):  # interleaved, so load on the machine hits both alike
        ours.append(_time_process(ours_cmd))
        peer.append(_time_process(peer_cmd))

    from missionlang import guards, units
    from missionlang.compiler import compile_text

    text = chain_mission(500)
    compile_text(text, name="warm_up.yaml")  # imports and the schema's one-off set-up
    compile_ms = []
    for _ in range(runs):
        # Per-text caches are emptied: each run compiles as a fresh `validate` process would.
        guards.parse_guard.cache_clear()
        units._parse_unit_exact.cache_clear()
        start = time.perf_counter()
        result = compile_text(text, name="chain_500.yaml")
        compile_ms.append((time.perf_counter() - start) * 1e3)
        if not result.ok:
            raise SystemExit("the generated mission does not compile: "
                             f"{result.diagnostics[0].message}")
    assert result.mission is not None
    n_states = len(result.mission.states)

    # The first compile in a fresh process also pays for the schema's one-off set-up.
    cold_code = (
        "import sys, time; sys.path.insert(0, sys.argv[1])\n"
        "from benchmarks.generate import chain_mission\n"
        "from missionlang.compiler import compile_text\n"
        "text = chain_mission(500); start = time.perf_counter()\n"
        "ok = compile_text(text, name='chain_500.yaml').ok\n"
        "print((time.perf_counter() - start) * 1e3 if ok else -1)\n"
    )
    cold_ms = [float(subprocess.run([sys.executable, "-c", cold_code, str(REPO)],
                                    capture_output=True, text=True, check=True).stdout)
               for _ in range(max(3, runs // 2))]

    figures = {
        "ours_s": statistics.median(ours),
        "ours_p90_s": _p90(ours),
        "check_jsonschema_s": statistics.median(peer),
        "check_jsonschema_p90_s": _p90(peer),
        "ratio": statistics.median(ours) / statistics.median(peer),
        "compile_500_states_ms": statistics.median(compile_ms),
        "compile_500_states_p90_ms": _p90(compile_ms),
        "compile_500_states_first_in_process_ms": statistics.median(cold_ms),
        "compiled_states": n_states,
        "runs": runs,
        "mission": os.path.relpath(args.mission, REPO),
        "python": platform.python_version(),
        "machine": platform.machine(),
        "env": env_note,
    }
    rows = [
        ("missionlang validate (process)", f"{figures['ours_s'] * 1e3:.0f} ms",
         f"{figures['ours_p90_s'] * 1e3:.0f} ms", ""),
        ("check-jsonschema (process)", f"{figures['check_jsonschema_s'] * 1e3:.0f} ms",
         f"{figures['check_jsonschema_p90_s'] * 1e3:.0f} ms", ""),
        ("ratio ours / check-jsonschema", f"{figures['ratio']:.2f}", "", "target <= 1.0"),
        (f"compile generated mission ({n_states} states)",
         f"{figures['compile_500_states_ms']:.1f} ms",
         f"{figures['compile_500_states_p90_ms']:.1f} ms", "target <= 200 ms"),
        ("  the same, first compile in a fresh process",
         f"{figures['compile_500_states_first_in_process_ms']:.1f} ms", "",
         "includes the schema's one-off set-up"),
    ]
    print(f"bench_validate: {runs} runs each, median and p90, {figures['mission']}")
    print(f"{'measure':<44} {'median':>10} {'p90':>10}  note")
    for name, med, p90, note in rows:
        print(f"{name:<44} {med:>10} {p90:>10}  {note}")
    if args.json_file:
        Path(args.json_file).write_text(json.dumps(figures, indent=2) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
