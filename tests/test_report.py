"""run.py report: the three files, a label for every paper row, a self-contained HTML."""
import json
import re

from app.engine import engine_version
from app.report.paper_rows import LABELS, paper_rows
from conftest import run_cli


def test_report_on_a_tiny_configuration_writes_md_html_and_json(tmp_path):
    out = tmp_path / "report"
    result = run_cli("report", "--out", str(out), "--tasks", "reach", "--experiments",
                     "tracking,holding_stiffness,joint_fit", "--seeds", "1", "--quick", timeout=600)
    assert result.returncode == 0, result.stderr
    report = json.loads((out / "report.json").read_text())
    assert (out / "report.md").read_text().startswith("# BHG-6 simulator against the paper")
    assert report["paper_rows"] and all(row["label"] in LABELS for row in report["paper_rows"])
    assert {row["quantity"].split(":")[0] for row in report["paper_rows"]} >= {"pressure tracking bandwidth (Hz), Fig. 8"}
    assert report["tasks"]["reach"]["trials"] == 1
    assert report["engine"] == engine_version() and f"PyBullet {engine_version()}" in (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    sources = re.findall(r"src='([^']*)'", page) + re.findall(r'src="([^"]*)"', page)
    assert len(sources) == 3 and all(s.startswith("data:image/png;base64,") for s in sources)  # every figure inside
    assert not re.search(r"(href|src)=['\"]?(https?:|//|file:)", page) and "<link" not in page and "<script" not in page


def test_rows_are_labelled_from_the_measurement_not_the_wish():
    # An independent measurement inside its band is reproduced; outside, not reproduced.
    tug = {"ratios": {"both_vs_one_sided": 0.50, "both_vs_none": 0.30},
           "paper": {"both_vs_one_sided": 0.472, "both_vs_none": 0.106}}
    labels = {r["quantity"]: r["label"] for r in paper_rows({"tug_stress": tug})}
    assert labels["rod stress, both compliant / one side compliant, Fig. 12"] == "reproduced"
    assert labels["rod stress, both compliant / none compliant, Fig. 12"] == "not reproduced"
    tolerance = {"seeds": 1, "errors_mm": [0.0, 1.0, 2.0],
                 "angles": {"0": {"max_tolerated_mm": 0.0}, "45": {"max_tolerated_mm": 2.0}}}
    labels = {r["quantity"]: r["label"] for r in paper_rows({"approach_tolerance": tolerance})}
    assert labels["vertical error tolerated at every approach angle (mm), Fig. 13"] == "not reproduced"
    assert labels["approach angle with the largest tolerance (deg), Fig. 13"] == "reproduced"
