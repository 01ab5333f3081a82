# results_docs.py - the results pages, generated from the shipped campaigns' summary.json files
"""Results tables generated from ``docs/campaigns/*/summary.json``, so that no figure is typed by hand.

Each shipped campaign folder holds the ``summary.json`` and ``spec.toml`` that
``auvdock campaign`` wrote.  From them this module reads what was flown (the
spec, the seed, the run count, the autopilot, the navigation and the plant's
coefficient set) and what came out (the rates with their Wilson 95 %
intervals, the medians, p90s and maxima), and writes:

* ``docs/results/README.md``: a table per comparison (the truth against the
  sensors, the SMC against the PID, the shipped REMUS against the DSTO one,
  held-out seeds beside the tuned one), every campaign in detail, and the
  command that regenerates each folder;
* the headline table of ``README.md``.

A seed is *held out* when it differs from the seed of the shipped spec
(``campaigns/<name>.toml``), the one the tuning was done on.  Both pages keep
their hand-written text; only the blocks between the markers are generated.
"""
from dataclasses import dataclass
import json
import os
from pathlib import Path
import tomllib
from typing import Optional

from .choices import Controller, Navigation
from .markdown_blocks import page_with_block

__all__ = ["ShippedCampaign", "load_campaigns", "results_page_block", "headline_block", "results_pages",
           "RESULTS_KEY", "HEADLINE_KEY"]

RESULTS_KEY = "results"
HEADLINE_KEY = "headline results"

# the summary's rate names, as the tables call them
RATE_LABELS = {
    "first_attempt_captured": "first attempt",
    "captured_within_3_attempts": "within 3 attempts",
    "captured": "captured",
    "paper_grade_first_attempt": "paper-grade (≤ 5 cm, first attempt)",
    "judge_disagrees": "vehicle and station disagree",
    "errors": "errors",
}


@dataclass(frozen=True)
class ShippedCampaign:
    """One shipped campaign folder: what was flown, and its summary."""

    folder: Path          # docs/campaigns/<name>
    spec_name: str        # the spec's [campaign] name: paper, envelope
    seed: int
    runs: int
    tuned_seed: int       # the seed of the shipped spec campaigns/<spec_name>.toml
    tuned_runs: int       # and its run count
    controller: str       # smc or pid
    navigation: str       # perfect or sensors
    coefficient_set: int  # the plant's coefficient_set
    extra_overrides: tuple  # (key, value) pairs set on top of the shipped spec's [overrides]
    summary: dict

    @property
    def name(self) -> str:
        return self.folder.name

    @property
    def held_out(self) -> bool:
        """Flown on a seed that no choice was tuned on."""
        return self.seed != self.tuned_seed


def _read_toml(path: Path) -> dict:
    try:
        return tomllib.loads(Path(path).read_text())
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ValueError(f"{path}: {exc}") from None


def load_campaigns(campaigns_dir: Path, specs_dir: Path) -> list:
    """Every campaign folder under ``campaigns_dir`` with a summary.json, in the tables' order.

    Parameters
    ----------
    campaigns_dir : path-like
        The shipped campaigns (``docs/campaigns``).
    specs_dir : path-like
        The shipped specs (``campaigns``), whose seeds are the tuned ones.
    """
    found = []
    for summary_path in sorted(Path(campaigns_dir).glob("*/summary.json")):
        folder = summary_path.parent
        try:
            summary = json.loads(summary_path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise ValueError(f"{summary_path}: {exc}") from None
        stored = _read_toml(folder / "spec.toml")
        shipped = _read_toml(Path(specs_dir) / f"{summary['name']}.toml")
        inputs, overrides = stored.get("inputs", {}), stored.get("overrides", {})
        own = shipped.get("overrides", {})
        found.append(ShippedCampaign(
            folder=folder, spec_name=summary["name"], seed=int(summary["seed"]), runs=int(summary["runs"]),
            tuned_seed=int(shipped["campaign"]["seed"]), tuned_runs=int(shipped["campaign"]["runs"]),
            controller=Controller(inputs.get("controller", Controller.SMC)),
            navigation=Navigation(inputs.get("navigation", Navigation.PERFECT)),
            coefficient_set=int(overrides.get("plant.coefficient_set", 0)),
            extra_overrides=tuple((k, v) for k, v in overrides.items() if own.get(k) != v),
            summary=summary))
    return sorted(found, key=_order)


def _order(c: ShippedCampaign):
    return (c.spec_name != "paper", c.spec_name, c.navigation is not Navigation.PERFECT,
            c.controller is not Controller.SMC,
            c.coefficient_set, c.held_out, c.seed)


# ---------------------------------------------------------------------------- cells
def _percent(rate: dict) -> str:
    lo, hi = rate["wilson95"]
    return f"{100 * rate['rate']:.1f} % ({100 * lo:.1f}–{100 * hi:.1f})"


def _cm(metres: float) -> str:
    cm = 100 * metres
    return f"{cm:.2f}" if cm < 1 else f"{cm:.1f}"


def _miss(c: ShippedCampaign) -> str:
    s = c.summary["statistics"].get("nose_miss")
    return f"{_cm(s['median'])} cm ({_cm(s['p90'])})" if s else "—"


def _stat(c: ShippedCampaign, name: str, scale: float, fmt: str) -> str:
    s = c.summary["statistics"].get(name)
    if not s:
        return "—"
    return " / ".join(format(scale * s[k], fmt) for k in ("median", "p90", "max"))


def _rate(c: ShippedCampaign, name: str) -> str:
    r = c.summary["rates"].get(name)
    return _percent(r) if r else "—"


def _count(c: ShippedCampaign, name: str) -> str:
    r = c.summary["rates"].get(name)
    return f"{r['count']} of {c.runs}" if r else "—"


def _link(target: Path, page: Path, text: str) -> str:
    return f"[{text}]({Path(os.path.relpath(target, page.parent)).as_posix()})"


def _figure(c: ShippedCampaign, page: Path) -> str:
    png = c.folder.parent.parent / "figures" / f"campaign-{c.name}.png"
    return _link(png, page, "heatmap") if png.exists() else "—"


def _seed(c: ShippedCampaign) -> str:
    return f"{c.seed} (held out)" if c.held_out else f"{c.seed} (tuned on)"


# ---------------------------------------------------------------------------- tables

GROUPS = (
    ("The truth against the sensors",
     "The SMC on the shipped REMUS, fed the truth (`perfect`) or the Navigation FMU's estimates (`sensors`).",
     lambda c: c.controller is Controller.SMC and c.coefficient_set == 0 and not c.held_out),
    ("The SMC against the PID/ILOS baseline",
     "The same draws flown by each autopilot, on the truth and on the sensors.",
     lambda c: c.coefficient_set == 0 and not c.held_out),
    ("The shipped REMUS against the DSTO REMUS",
     "The SMC on the plant it was identified on (`coefficient_set` 0, Prestero's adjusted set) and on "
     "Hall and Anstee's DSTO set (2), which it was not identified on.",
     lambda c: c.controller is Controller.SMC and not c.held_out),
)


def _held_out_group(campaigns: list) -> list:
    """The tuned campaigns that have held-out twins, with those twins."""
    def kind(c):
        return (c.spec_name, c.controller, c.navigation, c.coefficient_set)
    kinds = {kind(c) for c in campaigns if c.held_out}
    return [c for c in campaigns if kind(c) in kinds]


def _group_table(campaigns: list, page: Path) -> list:
    lines = ["| campaign | spec | autopilot | navigation | plant set | seed | runs | first attempt | "
             "within 3 attempts | paper-grade | median nose miss (p90) | disagree | figure |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in campaigns:
        lines.append(
            f"| {_link(c.folder, page, c.name)} | `{c.spec_name}` | {c.controller.upper()} | "
            f"{c.navigation} | {c.coefficient_set} | {_seed(c)} | {c.runs} | "
            f"{_rate(c, 'first_attempt_captured')} | "
            f"{_rate(c, 'captured_within_3_attempts')} | {_rate(c, 'paper_grade_first_attempt')} | "
            f"{_miss(c)} | {_count(c, 'judge_disagrees')} | {_figure(c, page)} |")
    return lines


def _detail_table(campaigns: list) -> list:
    lines = ["| campaign | captured | errors | nose miss [cm] | hull angle [deg] | closing speed [m/s] | "
             "capture time [s] | wall time | runner |",
             "|---|---|---|---|---|---|---|---|---|"]
    for c in campaigns:
        s = c.summary
        lines.append(
            f"| `{c.name}` | {_rate(c, 'captured')} | {_count(c, 'errors')} | "
            f"{_stat(c, 'nose_miss', 100.0, '.2f')} | {_stat(c, 'hull_angle', 57.29577951308232, '.1f')} | "
            f"{_stat(c, 'closing_speed', 1.0, '.2f')} | {_stat(c, 'capture_time', 1.0, '.1f')} | "
            f"{s['wall_time_s'] / 60:.1f} min | {s.get('runner', '?')}, {s.get('workers', '?')} workers, "
            f"Python {s.get('machine', {}).get('python', '?')} |")
    return lines


def regenerate_command(c: ShippedCampaign, root: Path) -> str:
    """The command line that flies the campaign again into its folder (from the repository root)."""
    folder = Path(os.path.relpath(c.folder, root)).as_posix()
    words = ["auvdock", "campaign", f"campaigns/{c.spec_name}.toml", "--out", folder]
    if c.runs != c.tuned_runs:
        words += ["--runs", str(c.runs)]
    if c.held_out:
        words += ["--seed", str(c.seed)]
    if c.navigation is not Navigation.PERFECT:
        words += ["--navigation", c.navigation.value]
    if c.controller is not Controller.SMC:
        words += ["--controller", c.controller.value]
    for key, value in c.extra_overrides:
        words += ["--set", f"{key}={str(value).lower() if isinstance(value, bool) else value}"]
    return " ".join(words)


def results_page_block(campaigns: list, page: Path, root: Path) -> str:
    """The generated part of ``docs/results/README.md``."""
    lines = []
    for title, note, select in GROUPS:
        lines += [f"### {title}", "", note, "", *_group_table([c for c in campaigns if select(c)], page), ""]
    held = _held_out_group(campaigns)
    if held:
        lines += ["### Held-out seeds beside the tuned one", "",
                  "Every choice was made on the shipped spec's seed; the other seeds were flown only to "
                  "measure.", "", *_group_table(held, page), ""]
    lines += ["### Every campaign in detail", "",
              "Median / p90 / max over the runs that have the figure (a nose miss once the nose reached "
              "the docking plane, a capture time once captured); the wall time is the whole campaign's, "
              "on the machine its summary names.", "", *_detail_table(campaigns), "",
              "### Regenerating a campaign", "",
              "From the repository root; the heatmap is then copied to `docs/figures/campaign-<folder>.png`, "
              "and `auvdock docs` rewrites these tables.", "",
              "| campaign | command |", "|---|---|"]
    lines += [f"| `{c.name}` | `{regenerate_command(c, root)}` |" for c in campaigns]
    return "\n".join(lines)


def headline_block(campaigns: list, page: Path) -> str:
    """The README's table: the SMC on the shipped REMUS, every spec, navigation and seed."""
    lines = ["| campaign | navigation | seed | runs | first attempt | within 3 attempts | paper-grade | "
             "median nose miss (p90) |", "|---|---|---|---|---|---|---|---|"]
    for c in campaigns:
        if c.controller is Controller.SMC and c.coefficient_set == 0:
            lines.append(
                f"| {_link(c.folder, page, c.spec_name)} | {c.navigation} | {_seed(c)} | {c.runs} | "
                f"{_rate(c, 'first_attempt_captured')} | {_rate(c, 'captured_within_3_attempts')} | "
                f"{_rate(c, 'paper_grade_first_attempt')} | {_miss(c)} |")
    return "\n".join(lines)


def results_pages(root: Path, readme: Optional[bool] = None) -> dict:
    """Page -> its text with the generated blocks set: ``docs/results/README.md`` and ``README.md``.

    Parameters
    ----------
    root : path-like
        The repository root (it holds ``campaigns/``, ``docs/campaigns/`` and ``README.md``).
    readme : bool, optional
        Include ``README.md``'s headline table; by default, if the README exists.
    """
    root = Path(root)
    campaigns = load_campaigns(root / "docs" / "campaigns", root / "campaigns")
    if not campaigns:
        raise ValueError(f"{root / 'docs' / 'campaigns'}: no campaign folder with a summary.json")
    page = root / "docs" / "results" / "README.md"
    pages = {page: page_with_block(page, RESULTS_KEY, results_page_block(campaigns, page, root),
                                   title="Results")}
    top = root / "README.md"
    if readme or (readme is None and top.exists()):
        pages[top] = page_with_block(top, HEADLINE_KEY, headline_block(campaigns, top))
    return pages
