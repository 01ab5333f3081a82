"""The generated parts of the documentation are what their sources give now.

The FMU pages' interface tables come from the built FMUs' modelDescription.xml,
and the results tables (docs/results and the README) from the shipped
campaigns' summary.json files.  Both are compared as text: the generators are
deterministic (the same FMU or summary gives the same bytes), so any
difference is a change in the source that the page does not show yet.
"""
import json
from pathlib import Path
import shutil

import pytest

from auvdock.interface_docs import interface_pages, interface_table
from auvdock.markdown_blocks import begin_marker, end_marker, replace_block, stale_pages
from auvdock.results_docs import HEADLINE_KEY, results_pages
from auvdock.scenarios import FMUS

ROOT = Path(__file__).resolve().parents[1]


def _stale_message(stale, command):
    pages = ", ".join(str(Path(p).relative_to(ROOT)) for p in stale)
    return f"stale: {pages}; run `{command}` from the repository root and commit the pages"


@pytest.mark.fmu
def test_every_fmu_page_shows_the_interface_of_the_fmu_built_now(built):
    pages = interface_pages({name: built[name] for name in FMUS}, ROOT / "docs")
    assert set(pages) == {ROOT / "docs" / "fmus" / f"{name}.md" for name in FMUS}
    stale = stale_pages(pages)
    assert not stale, _stale_message(stale, "auvdock docs --only interfaces")


@pytest.mark.fmu
def test_every_interface_table_lists_each_variable_of_its_fmu_once(built):
    from fmpy import read_model_description
    for name in FMUS:
        names = [v.name for v in read_model_description(str(built[name])).modelVariables]
        rows = [line.split("|")[1].strip().strip("`") for line in interface_table(built[name]).splitlines()
                if line.startswith("| `")]
        assert sorted(rows) == sorted(names), name


@pytest.mark.unit
def test_the_results_pages_are_the_tables_of_the_shipped_summaries():
    pages = results_pages(ROOT, readme=True)
    assert set(pages) == {ROOT / "docs" / "results" / "README.md", ROOT / "README.md"}
    stale = stale_pages(pages)
    assert not stale, _stale_message(stale, "auvdock docs --only results")


def _one_campaign_root(tmp_path):
    """A repository root with one shipped campaign (paper) and its spec, and a README with the markers."""
    shutil.copytree(ROOT / "docs" / "campaigns" / "paper", tmp_path / "docs" / "campaigns" / "paper",
                    ignore=shutil.ignore_patterns("*.parquet", "*.png"))
    (tmp_path / "campaigns").mkdir()
    shutil.copy(ROOT / "campaigns" / "paper.toml", tmp_path / "campaigns")
    (tmp_path / "README.md").write_text(f"# x\n\n{begin_marker(HEADLINE_KEY)}\n{end_marker(HEADLINE_KEY)}\n")
    return tmp_path


@pytest.mark.unit
def test_a_changed_summary_makes_the_results_pages_stale_until_regenerated(tmp_path):
    from auvdock.cli import main
    root = _one_campaign_root(tmp_path)
    assert main(["docs", "--root", str(root), "--only", "results", "--check"]) == 1    # not written yet
    assert main(["docs", "--root", str(root), "--only", "results"]) == 0
    assert main(["docs", "--root", str(root), "--only", "results", "--check"]) == 0
    assert "100.0 % (96.3–100.0)" in (root / "README.md").read_text()
    summary_path = root / "docs" / "campaigns" / "paper" / "summary.json"
    summary = json.loads(summary_path.read_text())
    summary["rates"]["first_attempt_captured"].update(count=99, rate=0.99, wilson95=[0.9451, 0.9982])
    summary_path.write_text(json.dumps(summary))
    assert set(stale_pages(results_pages(root))) == {root / "docs" / "results" / "README.md",
                                                      root / "README.md"}
    assert main(["docs", "--root", str(root), "--only", "results"]) == 0
    assert "99.0 % (94.5–99.8)" in (root / "README.md").read_text()


@pytest.mark.unit
def test_the_hand_written_text_around_a_generated_block_is_kept():
    text = f"intro\n{begin_marker('k')}\nold\n{end_marker('k')}\noutro\n"
    assert replace_block(text, "k", "new") == f"intro\n{begin_marker('k')}\nnew\n{end_marker('k')}\noutro\n"


@pytest.mark.unit
def test_a_page_without_its_markers_is_refused_with_its_name(tmp_path, capsys):
    from auvdock.cli import main
    root = _one_campaign_root(tmp_path)
    (root / "README.md").write_text("# a README with no generated block\n")
    with pytest.raises(ValueError, match="README.md"):
        results_pages(root)
    assert main(["docs", "--root", str(root), "--only", "results"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "README.md" in err
