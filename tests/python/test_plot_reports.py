"""scripts/plot_reports.py on the CSV files the C++ report writer makes
(write_sample_reports: WriteReports on made-up results): every figure as
a valid PNG and SVG with its title, axis titles, legend entries, error
bars, the base policy's reference line, and the source paper's figures
where it has them. Needs AC_BUILD_DIR (ctest sets
it) and matplotlib (scripts/install_deps.sh)."""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import matplotlib  # noqa: F401  (a hard requirement: fail, not skip)
import pytest

BUILD = os.environ.get("AC_BUILD_DIR", "")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "scripts", "plot_reports.py")
SVG = "{http://www.w3.org/2000/svg}"

# Per figure: text the SVG must show, and the error bar groups it must hold.
EXPECTED = {
    "replay": (["Hit rate vs T_hit per replacement policy at C = 100",
                "T_hit (cosine similarity threshold)", "hit rate (%)",
                "LRU", "LFU", "FIFO", "Random", "Belady (approx.)"], []),
    "t_hit_sweep": (["SR and hit rate vs T_hit (N_hit = 1, C = 3000)",
                     "T_hit (cosine similarity threshold)",
                     "SR and hit rate (%, mean ± std over noise seeds)",
                     "SR, keys from encoder outputs",
                     "hit rate, keys from encoder inputs",
                     "SR, Base NFE=10 (no cache)"],
                    ["sr-keys-from-encoder-outputs",
                     "hit-rate-keys-from-encoder-outputs",
                     "sr-keys-from-encoder-inputs",
                     "hit-rate-keys-from-encoder-inputs"]),
    "capacity_sweep": (["SR and hit rate vs cache size (T_hit = 0.85, N_hit = 1)",
                        "cache capacity C (entries, log scale)",
                        "SR, keys from encoder outputs",
                        "SR, Base NFE=10 (no cache)", "100", "3000"],
                       ["sr-keys-from-encoder-outputs",
                        "hit-rate-keys-from-encoder-outputs"]),
    "table1_by_task": (["Success rate per task (Table 1 rows)", "method",
                        "SR (%, mean ± std over noise seeds)",
                        "press_button", "pick_place", "drawer",
                        "Base NFE=10", "near cache"],
                       ["press-button", "pick-place", "drawer"]),
    "table1": (["Success rate per method (Table 1), with the paper's",
                "method", "SR (%)",
                "SR, this fleet (mean ± std over noise seeds)",
                "SR, paper: pi0.5 on VLABench", "Base NFE=1", "near cache"],
               ["sr"]),
}

# Element ids of the paper's figures, per figure that draws them.
PAPER_IDS = {"table1": ["paper-sr"],
             "t_hit_sweep": ["paper-encoder-outputs", "paper-encoder-inputs"]}


@pytest.fixture(scope="module")
def reports(tmp_path_factory):
    assert BUILD, "AC_BUILD_DIR is not set (ctest sets it)"
    folder = tmp_path_factory.mktemp("reports")
    writer = os.path.join(BUILD, "tests", "support", "write_sample_reports")
    subprocess.run([writer, str(folder)], check=True, timeout=60)
    out = subprocess.run([sys.executable, SCRIPT, str(folder)], check=True,
                         capture_output=True, text=True, timeout=300)
    assert "wrote" in out.stdout
    return folder


def svg_texts(root):
    return {"".join(t.itertext()).strip() for t in root.iter(SVG + "text")}


def svg_groups(root):
    """Elements by id, each with how many paths it draws."""
    return {e.get("id"): len(list(e.iter(SVG + "path")))
            for e in root.iter() if e.get("id")}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_figure_is_a_png_and_an_svg_with_labels_and_error_bars(reports, name):
    with open(reports / f"{name}.png", "rb") as f:
        assert f.read(8) == b"\x89PNG\r\n\x1a\n"
    root = ET.parse(reports / f"{name}.svg").getroot()
    assert root.tag == SVG + "svg"
    texts, groups = svg_texts(root), svg_groups(root)
    texts_joined = "\n".join(texts)
    labels, error_bars = EXPECTED[name]
    for label in labels:
        assert label in texts_joined, (name, label, sorted(texts))
    for bars in error_bars:
        assert groups.get("errorbars-" + bars, 0) > 0, (name, bars)
    if name in ("t_hit_sweep", "capacity_sweep"):
        assert groups.get("reference-sr", 0) > 0
    for gid in PAPER_IDS.get(name, []):
        assert groups.get(gid, 0) > 0, (name, gid)
    if name == "t_hit_sweep":
        assert "keys from VLM outputs (34.7-39.7)" in texts_joined


def test_the_papers_sr_is_drawn_at_its_value(reports, monkeypatch):
    """One dashed segment per Table 1 row the paper reports (near-cache
    rows counted by their N_hit), centred on its bar, at the paper's SR."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("plot_reports", SCRIPT)
    plot_reports = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(plot_reports)
    drawn = {}
    monkeypatch.setattr(plot_reports, "save",
                        lambda fig, ax, folder, name, *a: drawn.update({name: ax}))
    tables = {n: plot_reports.read_csv(str(reports), n)
              for n in plot_reports.TABLES}
    plot_reports.plot_table1(str(reports), tables)
    paper = next(c for c in drawn["table1"].collections
                 if c.get_gid() == "paper-sr")
    methods = [r["Method"] for r in tables["table1"]]
    want = {i: plot_reports.PAPER_SR[m.split(",")[0]]
            for i, m in enumerate(methods)
            if m.split(",")[0] in plot_reports.PAPER_SR}
    assert len(want) >= 4  # base NFE 10 and 1, N_hit = 1 and 0
    got = {round((seg[0][0] + seg[1][0]) / 2): seg[0][1]
           for seg in paper.get_segments()}
    assert got == want
    assert want[methods.index("Base NFE=10")] == 38.8


def test_a_missing_table_is_an_error_that_names_it(tmp_path):
    out = subprocess.run([sys.executable, SCRIPT, str(tmp_path)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode != 0
    assert "replay.csv is missing" in out.stderr
