"""The campaign report: the JSON document, the Markdown (a Table-I-like table with the
paper's numbers beside ours, per-trial outcome lines) and the PNG plots.

A campaign result is a plain dict (:func:`campaign_result`): the mission, seeds, workers,
wall time, metric config, the per-trial records of :mod:`.trials` and their
:func:`.stats.summarize`. :func:`to_json` turns one (and the ``--compare`` one) into the JSON
report; :func:`markdown` into the Markdown; :func:`write_plots` draws the pick-time histogram
and the rates with their Wilson intervals (matplotlib imported there only, through the
object-oriented ``Figure`` API, so no global backend is chosen). Imports the standard library
and :mod:`.stats`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from missionlang.campaign.stats import newcombe_difference, summarize

__all__ = ["PAPER", "campaign_result", "markdown", "to_json", "write_plots", "write_report"]

#: The paper's Table I (paper.md section VI-B, 101 trials, acceleration-based controller) and
#: the two numbers its text adds (pick success without recovery; velocity error).
PAPER: Mapping[str, Any] = {
    "pick_success": (91, 101),
    "pick_success_without_recovery": 0.80,
    "end_to_end": (85, 101),
    "pick_time_s": {"min": 6.5, "mean": 11.5, "max": 25.0},
    "mae_m": {"x": 0.021, "y": 0.025, "z": 0.01},
    "mae_yaw_rad": 0.03,
    "mae_velocity_m_s_below": 0.02,
}

REPORT_FILES = ("report.md", "campaign.json", "pick_times.png", "rates.png")


def campaign_result(*, mission: str, records: Sequence[Mapping[str, Any]], seed: int,
                    workers: int, executor: str, wall_time_s: float,
                    config: Mapping[str, Any], until_s: float, world: str | None,
                    overrides: Mapping[str, str], requested: int,
                    interrupted: bool = False) -> dict[str, Any]:
    return {"mission": mission, "records": list(records), "summary": summarize(records),
            "coverage": _coverage(mission, overrides, records),
            "seed": seed, "workers": workers, "executor": executor,
            "wall_time_s": wall_time_s, "config": dict(config), "until_s": until_s,
            "world": world, "overrides": dict(overrides), "requested": requested,
            "interrupted": interrupted}


def _coverage(mission: str, overrides: Mapping[str, str],
              records: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """Which of the mission's transitions the trials ran (missionlang.coverage), or None when
    the mission does not compile here."""
    from missionlang.compiler import compile_file
    from missionlang.coverage import Coverage

    compiled = compile_file(mission, overrides=dict(overrides)).mission
    if compiled is None:
        return None
    cover = Coverage(compiled)
    for record in records:
        cover.record(record.get("fired") or ())
    return cover.to_json() | {"text": cover.text()}


def _clean(value: Any) -> Any:
    """NaN and infinity become null (JSON has neither)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    return value


def _one(result: Mapping[str, Any]) -> dict[str, Any]:
    s = result["summary"]
    records = [{k: v for k, v in r.items() if k != "traceback"} for r in result["records"]]
    return {
        "trials": len(result["records"]),
        "pick_success_rate": s["pick"]["rate"],
        "end_to_end_success_rate": s["end_to_end"]["rate"],
        "pick_time_s": {k: s["pick_time_s"][k] for k in ("min", "mean", "max")},
        "mae_m": dict(s["mae_m"]),
        "mae_yaw_rad": s["mae_yaw_rad"],
        "wall_time_s": result["wall_time_s"],
        # extra keys
        "intervals": {"pick_success_rate": s["pick"]["interval"],
                      "end_to_end_success_rate": s["end_to_end"]["interval"],
                      "method": "Wilson score, 95 %"},
        "counts": {"packages_attempted": s["pick"]["n"], "packages_picked": s["pick"]["k"],
                   "end_to_end_successes": s["end_to_end"]["k"], "retries": s["retries"],
                   "pick_times": s["pick_time_s"]["n"], "outcomes": s["outcomes"],
                   "trial_errors": s["errors"], "chance_faults": s.get("chance_faults", {})},
        "mae_velocity_m_s": s["mae_velocity_m_s"],
        "mae_norm_m": s["mae_norm_m"],
        "mae_source": s["mae_source"],
        "mission": result["mission"],
        "seeds": [result["seed"], result["seed"] + len(result["records"]) - 1]
        if result["records"] else [],
        "requested_trials": result["requested"],
        "interrupted": result["interrupted"],
        "workers": result["workers"],
        "executor": result["executor"],
        "until_s": result["until_s"],
        "world": result["world"],
        "overrides": result["overrides"],
        "metric_config": result["config"],
        "coverage": {k: v for k, v in (result.get("coverage") or {}).items() if k != "text"},
        "per_trial": records,
    }


def _paired(a: Sequence[Mapping[str, Any]], b: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    by_seed = {r["seed"]: bool(r["metrics"]["end_to_end"]) for r in b}
    out = {"both": 0, "only_mission": 0, "only_compare": 0, "neither": 0}
    for r in a:
        if r["seed"] not in by_seed:
            continue
        x, y = bool(r["metrics"]["end_to_end"]), by_seed[r["seed"]]
        out["both" if x and y else "only_mission" if x else "only_compare" if y
            else "neither"] += 1
    return out


def difference(a: Mapping[str, Any], b: Mapping[str, Any]) -> dict[str, Any]:
    """Mission minus compare: the rates with Newcombe intervals, the times and errors."""
    sa, sb = a["summary"], b["summary"]
    out: dict[str, Any] = {}
    for key, name in (("pick", "pick_success_rate"), ("end_to_end", "end_to_end_success_rate")):
        d, lo, hi = newcombe_difference(sa[key]["k"], sa[key]["n"], sb[key]["k"], sb[key]["n"])
        out[name] = {"difference": d, "interval": [lo, hi]}
    out["pick_time_s"] = {k: _sub(sa["pick_time_s"][k], sb["pick_time_s"][k])
                          for k in ("min", "mean", "max")}
    out["mae_m"] = {k: _sub(sa["mae_m"][k], sb["mae_m"][k]) for k in ("x", "z")}
    out["mae_yaw_rad"] = _sub(sa["mae_yaw_rad"], sb["mae_yaw_rad"])
    out["end_to_end_paired"] = _paired(a["records"], b["records"])
    return out


def _sub(x: float | None, y: float | None) -> float | None:
    return None if x is None or y is None else x - y


def to_json(result: Mapping[str, Any], compare: Mapping[str, Any] | None = None
            ) -> dict[str, Any]:
    """The JSON report; with ``compare``, its own report under ``compare`` and the
    differences (mission minus compare) under ``difference``."""
    doc = _one(result)
    doc["paper"] = {"source": "paper.md section VI-B, Table I", **_clean(dict(PAPER))}
    if compare is not None:
        doc["compare"] = _one(compare)
        doc["difference"] = difference(result, compare)
    return _clean(doc)  # type: ignore[no-any-return]


# ---------------------------------------------------------------------- Markdown
def _pct(rate: float | None) -> str:
    return "–" if rate is None else f"{100 * rate:.1f} %"


def _rate_cell(r: Mapping[str, Any]) -> str:
    if not r["n"]:
        return "– (0 attempts)"
    lo, hi = r["interval"]
    return f"{_pct(r['rate'])} ({r['k']}/{r['n']}) [{100 * lo:.1f}, {100 * hi:.1f}]"


def _num(value: float | None, scale: float = 1.0, unit: str = "", digits: int = 2) -> str:
    return "–" if value is None else f"{value * scale:.{digits}f}{' ' + unit if unit else ''}"


def _rows(s: Mapping[str, Any]) -> list[str]:
    pt = s["pick_time_s"]
    return [
        _rate_cell(s["pick"]),
        _rate_cell(s["end_to_end"]),
        _num(pt["min"], unit="s", digits=1),
        _num(pt["mean"], unit="s", digits=1),
        _num(pt["max"], unit="s", digits=1),
        _num(s["mae_m"]["x"], 100, "cm"),
        "– (planar sim)",
        _num(s["mae_m"]["z"], 100, "cm"),
        _num(s["mae_yaw_rad"], unit="rad", digits=3),
        _num(s["mae_velocity_m_s"], 100, "cm/s"),
    ]


_METRICS = ("Pick success rate", "End-to-end success rate", "Min pick time", "Mean pick time",
            "Max pick time", "Mean absolute error x", "Mean absolute error y",
            "Mean absolute error z", "Mean absolute error yaw", "Mean absolute velocity error")


def _paper_rows() -> list[str]:
    k, n = PAPER["pick_success"]
    ek, en = PAPER["end_to_end"]
    pt = PAPER["pick_time_s"]
    return [f"{k}/{n} ({100 * k / n:.1f} %) with recovery; 80 % without",
            f"{ek}/{en} ({100 * ek / en:.1f} %)",
            f"{pt['min']} s", f"{pt['mean']} s", f"{pt['max']:g} s",
            "2.1 cm", "2.5 cm", "1 cm", "0.03 rad", "< 2 cm/s (text)"]


def _diff_rows(a: Mapping[str, Any], b: Mapping[str, Any]) -> list[str]:
    d = difference(a, b)
    cells = []
    for key in ("pick_success_rate", "end_to_end_success_rate"):
        v = d[key]
        if v["difference"] is None or not math.isfinite(v["difference"]):
            cells.append("–")
        else:
            lo, hi = v["interval"]
            cells.append(f"{100 * v['difference']:+.1f} pp [{100 * lo:+.1f}, {100 * hi:+.1f}]")
    for k in ("min", "mean", "max"):
        x = d["pick_time_s"][k]
        cells.append("–" if x is None else f"{x:+.1f} s")
    for k in ("x",):
        x = d["mae_m"][k]
        cells.append("–" if x is None else f"{100 * x:+.2f} cm")
    cells.append("–")
    x = d["mae_m"]["z"]
    cells.append("–" if x is None else f"{100 * x:+.2f} cm")
    x = d["mae_yaw_rad"]
    cells.append("–" if x is None else f"{x:+.3f} rad")
    sa, sb = a["summary"]["mae_velocity_m_s"], b["summary"]["mae_velocity_m_s"]
    cells.append("–" if sa is None or sb is None else f"{100 * (sa - sb):+.2f} cm/s")
    return cells


def _chance_text(counts: Mapping[str, int]) -> str:
    """``attach failed 31 of 340 attempts, ...`` from an adapter's chance-fault counts."""
    parts = []
    for what, tried, failed in (("attach", "attach_attempts", "attach_failures"),
                                ("adhesion", "adhesion_attempts", "adhesion_failures")):
        if counts.get(tried):
            parts.append(f"{what} failed {counts.get(failed, 0)} of {counts[tried]} attempts")
    for key, label in (("frames_dropped", "camera frames dropped"),
                       ("marker_dropouts", "marker drop-outs (1 s each)")):
        if key in counts:
            parts.append(f"{label} {counts[key]}")
    known = {"attach_attempts", "attach_failures", "adhesion_attempts", "adhesion_failures",
             "frames_dropped", "marker_dropouts"}
    parts += [f"{k} {v}" for k, v in sorted(counts.items()) if k not in known]
    return ", ".join(parts)


def _name(result: Mapping[str, Any]) -> str:
    return Path(result["mission"]).name


def _trial_lines(result: Mapping[str, Any]) -> list[str]:
    lines = ["| trial | seed | outcome | final state | picked / attempted (retries) | "
             "pick times (s) | placed | end-to-end | sim time (s) | wall (s) |",
             "|---:|---:|---|---|---|---|---:|---|---:|---:|"]
    for r in result["records"]:
        m = r["metrics"]
        retries = sum(p["attempts"] for p in m["picks"]) - m["packages_attempted"]
        times = ", ".join(f"{p['time_s']:.1f}" for p in m["picks"] if p["time_s"] is not None)
        outcome = r["outcome"] + (f": {r['error']}" if r.get("error") else "")
        lines.append(f"| {r['index']} | {r['seed']} | {outcome} | {r['final_state'] or '–'} | "
                     f"{m['packages_picked']} / {m['packages_attempted']} ({retries}) | "
                     f"{times or '–'} | {m['packages_placed']} | "
                     f"{'yes' if m['end_to_end'] else 'no'} | {r['sim_time_s']:.2f} | "
                     f"{r['wall_time_s']:.2f} |")
    return lines


_SOURCES = {
    "flight.error": "the behaviors' flight.error.x|z|yaw|speed signals",
    "flight.reference": "|flight.reference.* - pose.*| (the behaviors' reference signals)",
    "tracking.error": "the adapter's tracking.error (a distance: no x, z, yaw)",
    "none": "no tracking-error source was published on the flying ticks: the errors are "
            "unknown (the behaviors need to publish flight.error.x, flight.error.z, "
            "flight.error.yaw, flight.error.speed)",
}


def markdown(result: Mapping[str, Any], compare: Mapping[str, Any] | None = None) -> str:
    """The Markdown report."""
    s = result["summary"]
    n = len(result["records"])
    title = f"# Campaign: {_name(result)}" + (f" vs {_name(compare)}" if compare else "")
    lines = [title, ""]
    seeds = f"seeds {result['seed']}–{result['seed'] + n - 1}" if n else "no trials"
    lines.append(f"{n} trials ({seeds}) of `{result['mission']}` on {result['executor']} "
                 f"with {result['workers']} worker{'s' * (result['workers'] != 1)}, "
                 f"at most {result['until_s']:g} s of sim time each; wall time "
                 f"{result['wall_time_s']:.1f} s."
                 + (f" Interrupted: {n} of {result['requested']} trials ran."
                    if result["interrupted"] else ""))
    if compare is not None:
        lines.append(f"Compared on the same seeds with `{compare['mission']}` (wall time "
                     f"{compare['wall_time_s']:.1f} s).")
    lines.append("")
    if compare is None:
        lines += ["| metric | ours (95 % Wilson interval) | paper (Table I) |",
                  "|---|---|---|"]
        for metric, ours, paper in zip(_METRICS, _rows(s), _paper_rows(), strict=True):
            lines.append(f"| {metric} | {ours} | {paper} |")
    else:
        a, b = _name(result), _name(compare)
        lines += [f"| metric | {a} | {b} | difference ({a} − {b}) | paper (Table I) |",
                  "|---|---|---|---|---|"]
        for metric, x, y, d, paper in zip(_METRICS, _rows(s), _rows(compare["summary"]),
                                          _diff_rows(result, compare), _paper_rows(),
                                          strict=True):
            lines.append(f"| {metric} | {x} | {y} | {d} | {paper} |")
        p = difference(result, compare)["end_to_end_paired"]
        lines += ["", f"End-to-end on the same seeds: both {p['both']}, only {a} "
                  f"{p['only_mission']}, only {b} {p['only_compare']}, neither {p['neither']}."]
    lines += ["",
              "Rates: [lower, upper] is the 95 % Wilson score interval (pick success over "
              "packages whose pick started, retries included; end-to-end over trials); a "
              "difference's interval is Newcombe's (method 10), in percentage points. "
              "Paper: paper.md section VI-B, Table I (101 trials; the 80 % without recovery "
              "and the velocity error are from its text).", ""]
    for res in (result, compare):
        if res is None:
            continue
        src = res["summary"]["mae_source"]
        lines.append(f"Tracking errors of {_name(res)}: "
                     + "; ".join(f"{part}: {_SOURCES.get(part, part)}"
                                 for part in src.split("+")) + ".")
        outcomes = ", ".join(f"{k} {v}" for k, v in res["summary"]["outcomes"].items())
        lines.append(f"Outcomes of {_name(res)}: {outcomes or 'none'}; retries "
                     f"{res['summary']['retries']}; false successes (success reported, the "
                     f"sim's ground truth disagrees; not end-to-end) "
                     f"{res['summary'].get('false_successes', 0)}.")
        chance = _chance_text(res["summary"].get("chance_faults") or {})
        if chance:
            lines.append(f"Chance faults the world injected in {_name(res)}: {chance}.")
        lines.append("")
    for res in (result, compare):
        if res is None or not res.get("coverage"):
            continue
        lines += [f"## Transition coverage of {_name(res)}", "",
                  "Recovery edges first; NEVER marks an edge no trial took.", "", "```",
                  res["coverage"]["text"], "```", ""]
    for res in (result, compare):
        if res is None:
            continue
        lines += [f"## Trials of {_name(res)}", "", *_trial_lines(res), ""]
    return "\n".join(lines)


# ---------------------------------------------------------------------- plots
def write_plots(folder: Path, result: Mapping[str, Any],
                compare: Mapping[str, Any] | None = None) -> list[Path]:
    """``pick_times.png`` (histogram, the paper's mean marked) and ``rates.png`` (pick and
    end-to-end success with Wilson intervals, the paper's values marked)."""
    from matplotlib.figure import Figure

    runs = [r for r in (result, compare) if r is not None]
    out: list[Path] = []

    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    series = [(res, [p["time_s"] for r in res["records"] for p in r["metrics"]["picks"]
                     if p["time_s"] is not None]) for res in runs]
    every = [t for _, times in series for t in times]
    drawn = bool(every)
    if every:  # the same bins for both missions
        lo, hi = min(every), max(every)
        count = min(20, max(5, len(every) // 3))
        step = (hi - lo) / count if hi > lo else 1.0
        bins = [lo + i * step for i in range(count + 1)]
        for res, times in series:
            if times:
                ax.hist(times, bins=bins, alpha=0.6,
                        label=f"{_name(res)} ({len(times)} picks)")
    ax.axvline(PAPER["pick_time_s"]["mean"], color="k", linestyle="--",
               label="paper mean 11.5 s")
    if not drawn:
        ax.text(0.5, 0.5, "no successful picks", ha="center", va="center",
                transform=ax.transAxes)
    ax.set_xlabel("pick time (s)")
    ax.set_ylabel("packages")
    ax.set_title("Pick time: first pick_start entry to pick_done entry")
    ax.legend()
    path = folder / "pick_times.png"
    fig.savefig(path, dpi=110)
    out.append(path)

    fig = Figure(figsize=(6.4, 4.0), layout="constrained")
    ax = fig.add_subplot()
    width = 0.8 / len(runs)
    for j, res in enumerate(runs):
        s = res["summary"]
        for i, key in enumerate(("pick", "end_to_end")):
            r = s[key]
            if not r["n"]:
                continue
            lo, hi = r["interval"]
            x = i + (j - (len(runs) - 1) / 2) * width
            ax.bar(x, r["rate"], width, color=f"C{j}",
                   label=_name(res) if i == 0 or not s["pick"]["n"] else None)
            ax.errorbar(x, r["rate"], yerr=[[max(0.0, r["rate"] - lo)],
                                            [max(0.0, hi - r["rate"])]], color="k", capsize=4)
    k, n = PAPER["pick_success"]
    ek, en = PAPER["end_to_end"]
    ax.scatter([0, 1], [k / n, ek / en], marker="D", color="k", zorder=3,
               label="paper (Table I)")
    ax.set_xticks([0, 1], ["pick success", "end-to-end success"])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("rate (95 % Wilson interval)")
    ax.legend(loc="lower right")
    path = folder / "rates.png"
    fig.savefig(path, dpi=110)
    out.append(path)
    return out


def write_report(folder: Path, result: Mapping[str, Any],
                 compare: Mapping[str, Any] | None = None, *, plots: bool = True
                 ) -> list[Path]:
    """report.md, campaign.json and (``plots``) the plots in ``folder`` (created); the text
    files first, so a plotting failure loses neither."""
    folder.mkdir(parents=True, exist_ok=True)
    md = folder / "report.md"
    md.write_text(markdown(result, compare) + "\n", encoding="utf-8")
    js = folder / "campaign.json"
    js.write_text(json.dumps(to_json(result, compare), indent=2) + "\n", encoding="utf-8")
    return [md, js, *(write_plots(folder, result, compare) if plots else [])]
